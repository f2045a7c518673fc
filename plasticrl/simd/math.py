"""Vectorised transcendentals for :class:`~plasticrl.simd.types.LaneVec` (lanes_fast): Cephes'
rational and polynomial forms (Moshier 1989) for ``exp`` (positive arguments), ``tanh`` and
``sin``/``cos``, at most 2 ulp from libm (:func:`approximation_errors`), and the same functions on numpy
arrays (:func:`fast_tanh`, :func:`fast_sin`, :func:`fast_cos`). Knows nothing of tasks or rules.
"""

from functools import lru_cache

import numpy as np
from numba import njit

from .types import vabs, vfloor, vload, vpow2, vstore, vwhere

# ---------------------------------------------------------------------------------------------------
# lanes_fast: vectorised transcendentals (Cephes' rational/polynomial forms, Moshier 1989).
# ---------------------------------------------------------------------------------------------------

_LOG2E = 1.4426950408889634073599
_EXP_C1, _EXP_C2 = 6.93145751953125e-1, 1.42860682030941723212e-6
_EXP_P = (1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1)
_EXP_Q = (3.00198505138664455042e-6, 2.52448340349684104192e-3, 2.27265548208155028766e-1, 2.00000000000000000009e0)
_TANH_P = (-9.64399179425052238628e-1, -9.92877231001918586564e1, -1.61468768441708447952e3)
_TANH_Q = (1.12811678491632931402e2, 2.23548839060100448583e3, 4.84406305325125486048e3)
_SIN = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
        -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_COS = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
        2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_DP1, _DP2, _DP3 = 7.85398125648498535156e-1, 3.77489470793079817668e-8, 2.69515142907905952645e-15
_FOPI = 1.27323954473516268615  # 4 / pi
TANH_SATURATE = 20.0  # tanh(20) rounds to 1.0; larger |x| are clamped there


@njit(error_model="numpy")
def vexp_pos(z):
    """``exp(z)`` for lanes with ``0 <= z <= 41`` (Cephes exp: reduction by ln 2, a (2,3) rational)."""
    px = vfloor(_LOG2E * z + 0.5)
    z = z - px * _EXP_C1
    z = z - px * _EXP_C2
    xx = z * z
    p = z * ((_EXP_P[0] * xx + _EXP_P[1]) * xx + _EXP_P[2])
    q = ((_EXP_Q[0] * xx + _EXP_Q[1]) * xx + _EXP_Q[2]) * xx + _EXP_Q[3]
    z = p / (q - p)
    z = 1.0 + 2.0 * z
    return z * vpow2(px)


@njit(error_model="numpy")
def vtanh(x):
    """tanh, lane-wise: ``x + x^3 P(x^2)/Q(x^2)`` for ``|x| <= 0.625``, else ``1 - 2/(exp(2|x|) + 1)``."""
    a = vabs(x)
    a = vwhere(a > TANH_SATURATE, TANH_SATURATE, a)
    big = 1.0 - 2.0 / (vexp_pos(2.0 * a) + 1.0)
    big = vwhere(x < 0.0, -big, big)
    s = x * x
    p = (_TANH_P[0] * s + _TANH_P[1]) * s + _TANH_P[2]
    q = ((s + _TANH_Q[0]) * s + _TANH_Q[1]) * s + _TANH_Q[2]
    small = vwhere(s == 0.0, x, x + x * s * (p / q))  # (x * x underflowed: tanh x = x, the sign of -0.0 kept)
    return vwhere(a > 0.625, big, small)


@njit(error_model="numpy")
def vsincos(x):
    """``(sin x, cos x)`` lane-wise (Cephes: reduction by pi/4 in three parts, degree-6 polynomials)."""
    ax = vabs(x)
    y = vfloor(ax * _FOPI)
    y = vwhere(y - 2.0 * vfloor(y * 0.5) == 1.0, y + 1.0, y)  # to an even octant
    j = y - 8.0 * vfloor(y * 0.125)  # 0, 2, 4 or 6
    z = ((ax - y * _DP1) - y * _DP2) - y * _DP3
    zz = z * z
    ps = z + z * zz * (((((_SIN[0] * zz + _SIN[1]) * zz + _SIN[2]) * zz + _SIN[3]) * zz + _SIN[4]) * zz + _SIN[5])
    pc = 1.0 - 0.5 * zz + zz * zz * (((((_COS[0] * zz + _COS[1]) * zz + _COS[2]) * zz + _COS[3]) * zz + _COS[4]) * zz
                                     + _COS[5])
    j0, j2, j4 = j == 0.0, j == 2.0, j == 4.0
    s = vwhere(j0, ps, vwhere(j2, pc, vwhere(j4, -ps, -pc)))
    c = vwhere(j0, pc, vwhere(j2, -ps, vwhere(j4, -pc, ps)))
    return vwhere(x < 0.0, -s, s), c


@njit(error_model="numpy")
def vcos(x):
    return vsincos(x)[1]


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
