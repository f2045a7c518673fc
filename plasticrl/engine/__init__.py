"""The engine: a population or a test phase as one parallel kernel call (simulate), trials in SIMD lanes (lanes),
the tie-break branches and their memoisation and exact expectation (branches)."""
