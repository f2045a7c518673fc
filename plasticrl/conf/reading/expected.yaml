# @package _global_
# A departure from Section 3.5: the exact expected fitness over the tie-break branches instead of sampled
# trials (docs/semantics.md, "Branch-exact trials").
task:
  fitness:
    mode: expected
