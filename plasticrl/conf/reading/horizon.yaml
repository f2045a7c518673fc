# @package _global_
# A departure from Section 3.5: a longer fitness horizon, 30 episodes with the mean over the last 10 (the
# paper's is 10, last 3), so a rule must hold its level past the first few episodes to score (docs/sync.md:
# rules that train well and degrade in testing). For the tasks whose fitness uses 10 episodes; the NS task's
# fitness already spans its 350.
# Pinned: the synapse order, the bias position, the output layer and the rule's reset, so that the preset
# names the same reading whatever the uniform default is (docs/semantics.md, "The study").
policy:
  order: output
  bias_position: last
  output: tanh
rule:
  state_reset: step
task:
  fitness:
    episodes: 30
    last: 10
