# @package _global_
# The bias synapse first in each output's sweep (docs/semantics.md, "screen of single readings": acrobot -83.8 at
# 3 x 100 against the default's -146.7; mountain car unchanged).
policy:
  bias_position: first
