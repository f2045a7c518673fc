# @package _global_
# The uniform default reading, chosen by the study's criterion (docs/semantics.md, "The study": the smallest
# worst-task gap to Table 2's Gen 100 over seeds 0-2): argmax over the net input, input-major synapse order with
# the bias synapse last, every output keeps its tanh, the rule's state reset each step. Nothing to override.
# The previous default (output-major order) is +reading=output_major.
