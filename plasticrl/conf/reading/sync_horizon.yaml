# @package _global_
# Two departures together: the synchronous rule (reading sync) with the longer fitness horizon (reading
# horizon), to ask whether a fitness that sees 30 episodes closes sync's train/test gap (docs/sync.md).
defaults:
  - horizon
  - sync        # last: its pinned switches win over the fitness preset's
