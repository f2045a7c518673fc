# @package _global_
# Input-major synapse order (all synapses out of input 0, then input 1, ...), the uniform default since session 5
# (docs/semantics.md, "The study"); the reading under which acrobot
# converges on every branch (docs/semantics.md: -67.0 with task.fitness.trials=3).
# Pinned: the synapse order, the bias position, the output layer and the rule's reset, so that the preset
# names the same reading whatever the uniform default is (docs/semantics.md, "The study").
policy:
  order: input
  bias_position: last
  output: tanh
rule:
  state_reset: step
