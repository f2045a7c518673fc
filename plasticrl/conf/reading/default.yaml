# @package _global_
# The uniform default reading (docs/semantics.md): argmax over the net input, output-major order with the bias
# synapse last, every output keeps its tanh, the rule's state reset each step. Nothing to override.
