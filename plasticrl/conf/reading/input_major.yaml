# @package _global_
# Input-major synapse order (all synapses out of input 0, then input 1, ...): the reading under which acrobot
# converges on every branch (docs/semantics.md: -67.0 with task.fitness.trials=3).
policy:
  order: input
