# @package _global_
# The bias synapse first in each output's sweep (docs/semantics.md, "screen of single readings": acrobot -83.8 at
# 3 x 100 against the default's -146.7; mountain car unchanged).
# Pinned: the synapse order, the bias position, the output layer and the rule's reset, so that the preset
# names the same reading whatever the uniform default is (docs/semantics.md, "The study").
policy:
  order: output
  bias_position: first
  output: tanh
rule:
  state_reset: step
