# @package _global_
# Two departures together: the synchronous rule (reading sync) with the exact expected fitness over the
# tie-break branches (reading expected), to ask whether a fitness that sees every branch closes sync's
# train/test gap (docs/sync.md).
defaults:
  - expected
  - sync        # last: its pinned switches win over the fitness preset's
