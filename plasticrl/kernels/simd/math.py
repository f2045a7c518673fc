"""The portable transcendentals (:mod:`plasticrl.kernels.simd.generic`'s Cephes forms, which lanes_fast and
``evaluation.math=portable`` use) on numpy arrays (:func:`fast_tanh`, :func:`fast_sin`, :func:`fast_cos`, through
the lane vector code), and their error against libm (:func:`approximation_errors`: at most 2 ulp). Knows
nothing of tasks or rules.
"""

from functools import lru_cache

import numpy as np
from numba import njit

from plasticrl.kernels.simd.generic import exp_pos, p_sincos, p_tanh
from plasticrl.kernels.simd.types import vload, vstore

#: the lane kernel's names for the portable forms (:mod:`plasticrl.kernels.simd.generic`)
vexp_pos, vtanh, vsincos = exp_pos, p_tanh, p_sincos


@njit(error_model="numpy")
def vcos(x):
    return p_sincos(x)[1]


@lru_cache(maxsize=None)
def _elementwise(which: int):
    @njit(error_model="numpy")
    def apply(x, out):  # x, out: [rows, 8]
        for i in range(x.shape[0]):
            v = vload(x, i, 8)
            if which == 0:
                vstore(out, i, vtanh(v))
            elif which == 1:
                vstore(out, i, vsincos(v)[0])
            else:
                vstore(out, i, vsincos(v)[1])

    return apply


def _apply(which: int, x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    flat = x.reshape(-1)
    n = flat.shape[0]
    buf = np.zeros(((n + 7) // 8, 8))
    buf.reshape(-1)[:n] = flat
    out = np.empty_like(buf)
    _elementwise(which)(buf, out)
    return out.reshape(-1)[:n].reshape(x.shape)


def fast_tanh(x) -> np.ndarray:
    """lanes_fast's tanh on a numpy array (the same vector code the kernel runs)."""
    return _apply(0, x)


def fast_sin(x) -> np.ndarray:
    return _apply(1, x)


def fast_cos(x) -> np.ndarray:
    return _apply(2, x)


@njit(error_model="numpy")
def libm(which, x):
    """libm's tanh / sin / cos elementwise, as the scalar kernels call them (numba: np.tanh, np.sin, np.cos)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        if which == 0:
            out[i] = np.tanh(x[i])
        elif which == 1:
            out[i] = np.sin(x[i])
        else:
            out[i] = np.cos(x[i])
    return out


def approximation_errors(n: int = 2_000_001, seed: int = 0) -> dict:
    """Maximum absolute error and error in ulps of lanes_fast's tanh / sin / cos against libm (as the
    scalar kernels call it), on a dense grid plus random points over the ranges the tasks use."""
    rng = np.random.default_rng(seed)
    out = {}
    grids = {
        "tanh": np.concatenate([np.linspace(-25.0, 25.0, n), rng.standard_normal(n) * 3.0, np.linspace(-1e-3, 1e-3, 10001),
                                [0.625, -0.625, np.nextafter(0.625, 1.0), 20.0, -20.0, 19.5, 1e300, -1e300]]),
        "sin": np.concatenate([np.linspace(-100.0, 100.0, n), rng.uniform(-1e4, 1e4, n), np.linspace(-1e-3, 1e-3, 10001)]),
        "cos": np.concatenate([np.linspace(-100.0, 100.0, n), rng.uniform(-1e4, 1e4, n), np.linspace(-1e-3, 1e-3, 10001)]),
    }
    for which, (name, x) in enumerate(grids.items()):
        got, ref = _apply(which, x), libm(which, x)
        err = np.abs(got - ref)
        ulp = np.spacing(np.maximum(np.abs(ref), np.finfo(float).tiny))
        out[name] = {"max_abs": float(err.max()), "max_ulp": float((err / ulp).max()), "exact_share": float(np.mean(err == 0)),
                     "range": (float(x.min()), float(x.max())), "points": int(x.shape[0])}
    return out
