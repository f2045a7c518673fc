# @package _global_
# The output layer as the action's code (1 at the winner, 0 elsewhere), three actions, the rule's state reset
# per episode: the reading under which cart pole balances (docs/semantics.md). For cart pole it changes the task's
# action set from {-10, +10} N to {-10, 0, +10} N; the other tasks already have three actions.
# Pinned: the synapse order, the bias position, the output layer and the rule's reset, so that the preset
# names the same reading whatever the uniform default is (docs/semantics.md, "The study").
policy:
  order: output
  bias_position: last
  output: onehot
rule:
  state_reset: episode
task:
  physics:
    n_actions: 3
