"""The independent plain-Python reference the tests hold the kernels to (reference)."""
