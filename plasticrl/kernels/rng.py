"""Counter-free, thread-independent random streams for the kernels.

Each RL trial owns one 64-bit SplitMix64 state (Steele, Lea & Flood 2014), seeded from the run's seed
and the trial's coordinates by :func:`stream_seed`. No kernel touches ``np.random``: its state is per
thread in numba's ``prange`` and would make results depend on the thread count.
"""

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True)
def mix64(z):
    """SplitMix64's output function: a bijective 64-bit mixer."""
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def next_u64(state):
    """Advance the one-element ``uint64`` array ``state`` and return the next draw."""
    state[0] += _GOLDEN
    return mix64(state[0])


@njit(cache=True)
def randint(state, n):
    """Uniform integer in ``[0, n)`` (n small; bias below 2**-50)."""
    u = (next_u64(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    k = int(u * n)
    return k if k < n else n - 1


@njit(cache=True)
def stream_seed(seed, a, b):
    """Seed of the stream at coordinates ``(a, b)`` (e.g. individual, trial) under ``seed``."""
    z = mix64(np.uint64(seed) + _GOLDEN)
    z = mix64(z ^ (np.uint64(a) * _M1 + _GOLDEN))
    return mix64(z ^ (np.uint64(b) * _M2 + _GOLDEN))
