"""How many of 10^6 inputs glibc's two math variants give other bits for, as Python's math and numba's kernels call
them. Run twice and compare:

    .venv/bin/python docs/results/determinism/libm_points.py a.npy
    GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F .venv/bin/python docs/results/determinism/libm_points.py b.npy
    .venv/bin/python docs/results/determinism/libm_points.py --compare a.npy b.npy
"""

import math
import sys

import numpy as np
from numba import njit


@njit
def compiled(x, out):
    for i in range(x.shape[0]):
        out[0, i] = np.sin(x[i])
        out[1, i] = np.cos(x[i])
        out[2, i] = np.tanh(x[i])
        out[3, i] = np.exp(x[i] * 0.1)


if sys.argv[1] == "--compare":
    a, b = np.load(sys.argv[2]), np.load(sys.argv[3])
    for k, name in enumerate(("sin", "cos", "tanh", "exp")):
        print(f"{name}: numba equals math here {bool((a[0, k] == a[1, k]).all())}; differ between the runs: "
              f"numba {(a[0, k] != b[0, k]).sum()}, math {(a[1, k] != b[1, k]).sum()} of {a.shape[2]}")
else:
    x = np.random.default_rng(0).uniform(-20, 20, 1_000_000)
    out = np.empty((4, x.shape[0]))
    compiled(x, out)
    py = np.array([[f(v) for v in x] for f in (math.sin, math.cos, math.tanh)] + [[math.exp(v * 0.1) for v in x]])
    np.save(sys.argv[1], np.stack([out, py]))
