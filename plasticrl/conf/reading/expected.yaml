# @package _global_
# A departure from Section 3.5: the exact expected fitness over the tie-break branches instead of sampled
# trials (docs/semantics.md, "Branch-exact trials").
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
    mode: expected
