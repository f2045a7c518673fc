# @package _global_
# The synchronous rule of Section 5 (z^-n: each synapse keeps its own rule state, all update from the same
# pre-update values; docs/sync.md) with the output layer as the action's code (a sync rule with tanh outputs
# keeps tied outputs identical forever) and the states reset per episode ('step' means nothing under sync).
# A departure from the paper's ordered asynchronous update.
rule:
  update: sync
  state_reset: episode
policy:
  output: onehot
