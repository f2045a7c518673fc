# @package _global_
# The single-protocol candidate (a departure from Section 3.5, labelled as such): the uniform default's reading
# (input-major synapse order, bias last, every output keeps its tanh, the rule's state reset each step) with the
# exact expected fitness over the tie-break branches instead of sampled trials (docs/semantics.md,
# "Branch-exact trials"). Pinned like every preset, so it names the same reading whatever the default is.
policy:
  order: input
  bias_position: last
  output: tanh
rule:
  state_reset: step
task:
  fitness:
    mode: expected
