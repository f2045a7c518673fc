"""The numba sources, written once: the task families (envs/), the policy (policy), the rule forms (rule) and the
lane vector (simd/), the numbered random streams (rng). No kernel reads a config object."""
