# @package _global_
# Output-major synapse order (all synapses into output 0, then output 1, ...; the bias synapse last), tanh
# outputs, the rule's state reset each step: the uniform default until session 5, when the study's criterion
# chose input-major order instead (docs/semantics.md, "The study"). Mountain car reproduces under it (-104.3,
# seed 0), acrobot does not.
policy:
  order: output
  bias_position: last
  output: tanh
rule:
  state_reset: step
