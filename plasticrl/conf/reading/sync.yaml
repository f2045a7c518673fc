# @package _global_
# The synchronous rule of Section 5 (z^-n: each synapse keeps its own rule state, all update from the same
# pre-update values; docs/sync.md) with the output layer as the action's code (a sync rule with tanh outputs
# keeps tied outputs identical forever) and the states reset per episode ('step' means nothing under sync).
# A departure from the paper's ordered asynchronous update.
# Pinned: the synapse order, the bias position, the output layer and the rule's reset, so that the preset
# names the same reading whatever the uniform default is (docs/semantics.md, "The study").
policy:
  order: output
  bias_position: last
  output: onehot
rule:
  state_reset: episode
  update: sync
