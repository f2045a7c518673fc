"""The generic vocabulary: every equation of the package is written once in these words, and numba
compiles it for a float64 (the scalar kernel) and for a :class:`~plasticrl.kernels.simd.types.LaneVec` (the lane
kernel).

A *row* is one quantity: in the scalar kernel an entry of a 1-D array (``A[i]``), in the lane kernel a
row of a C-contiguous ``[rows, L]`` array (one value per lane). ``z`` is a witness of the width: a
``LaneVec`` in the lane kernel, anything else (a float, or the argument left out) in the scalar kernel.

* ``ld(A, i, z)`` / ``st(A, i, v)``: load / store row ``i``; ``splat(c, z)``: a constant;
* ``where(m, a, b)``: ``a if m else b`` (lane-wise select); ``anyof(m)``: any lane set; ``not_(m)``;
* ``fabs``, ``floor``; ``niter(x, mc)``: a loop count (the largest over the lanes);
* ``cos(x, mc)``, ``sincos(x, mc)``, ``tanh(x, mc)``: on a float, ``mc`` is :data:`LIBM` (0: the C library's
  ``cos``/``sin``/``tanh``, as ``np.cos`` etc. compile) or :data:`PORTABLE` (1: :func:`p_sincos`,
  :func:`p_tanh`); on lanes, ``mc = (fast, T, live)``: libm once per live lane (``live[l] >= 0``, through the
  scratch ``T[3, L]``), or the portable forms on the whole vector when ``fast``;
* ``p_tanh``, ``p_sincos``, ``exp_pos``, ``pow2``: the portable transcendentals (Cephes' forms in these same
  words), whose numbers depend on neither the CPU nor the C library.

Each lane makes the scalar code's IEEE operations in the same order, so the exact lane kernel and the
scalar kernel give byte-identical numbers, under either math. Knows nothing of tasks or rules.
"""

import math

import numpy as np
from numba import njit
from numba.core import types as nbtypes
from numba.extending import overload

from plasticrl.kernels.simd.types import LaneMask, LaneVec, vabs, vany, vfloor, vload, vpow2, vsplat, vstore, vwhere

__all__ = ["LIBM", "PORTABLE", "anyof", "cos", "exp_pos", "fabs", "floor", "ld", "niter", "not_", "p_sincos", "p_tanh",
           "per_step", "pow2", "sincos", "splat", "st", "tanh", "where"]

_NJ = dict(error_model="numpy")

#: The decorator of every function a trial kernel calls at each step (the envs' steps, the policy, the rule's
#: sweeps): inlined into the calling kernel in numba's IR, so that no step pays a call and the kernel's
#: compile-time switches reach every branch. LLVM's own inliner gave up on the larger ones (the rule's dispatch
#: over five forms): called, they ran mountain car's Eq. 3 trial at 0.3x of the inlined code
#: (docs/results/bench/inline.md). Called from Python, such a function compiles and caches as any other.
per_step = njit(inline="always", cache=True, **_NJ)


def ld(A, i, z):
    """Row ``i`` of ``A`` (see the module doc)."""
    return A[i]


def st(A, i, v):
    """Store ``v`` into row ``i`` of ``A``."""
    A[i] = v


def splat(c, z):
    """The number ``c`` as a value of ``z``'s kind."""
    return float(c)


def where(m, a, b):
    """``a`` where ``m`` holds, else ``b``."""
    return a if m else b


def anyof(m):
    """Whether ``m`` holds in any lane."""
    return bool(m)


def not_(m):
    return not m


def fabs(x):
    return abs(x)


def floor(x):
    return np.floor(x)


def niter(x, mc):
    """``int(x)``: a loop count; on lanes the largest of the lanes' counts (the others are masked)."""
    return int(x)


def pow2(n):
    """``2.0 ** n`` for an integral ``n`` in the normal exponent range (exact)."""
    return math.ldexp(1.0, int(n))


def cos(x, mc):
    return np.cos(x)


def sincos(x, mc):
    return np.sin(x), np.cos(x)


def tanh(x, mc):
    return np.tanh(x)


@overload(ld)
def _ld(A, i, z):
    if isinstance(z, LaneVec):
        return lambda A, i, z: vload(A, i, z)
    return lambda A, i, z: A[i]


@overload(st)
def _st(A, i, v):
    if isinstance(v, LaneVec):
        return lambda A, i, v: vstore(A, i, v)

    def impl(A, i, v):
        A[i] = v

    return impl


@overload(splat)
def _splat(c, z):
    if isinstance(z, LaneVec):
        return lambda c, z: vsplat(c, z)
    return lambda c, z: float(c)


@overload(where)
def _where(m, a, b):
    if isinstance(m, LaneMask):
        return lambda m, a, b: vwhere(m, a, b)
    return lambda m, a, b: a if m else b


@overload(anyof)
def _anyof(m):
    if isinstance(m, LaneMask):
        return lambda m: vany(m)
    return lambda m: m


@overload(not_)
def _not(m):
    if isinstance(m, LaneMask):
        return lambda m: ~m
    return lambda m: not m


@overload(fabs)
def _fabs(x):
    if isinstance(x, LaneVec):
        return lambda x: vabs(x)
    return lambda x: abs(x)


@overload(floor)
def _floor(x):
    if isinstance(x, LaneVec):
        return lambda x: vfloor(x)
    return lambda x: np.floor(x)


@njit(**_NJ)
def _lane_niter(x, mc):
    T = mc[1]
    vstore(T, 0, x)
    n = 0
    for l in range(T.shape[1]):
        n = max(n, int(T[0, l]))
    return n


@overload(pow2)
def _pow2(n):
    if isinstance(n, LaneVec):
        return lambda n: vpow2(n)
    return lambda n: math.ldexp(1.0, int(n))


# ---------------------------------------------------------------------------------------------------
# The portable transcendentals: Cephes' rational and polynomial forms (Moshier 1989) in the words above,
# so that one source compiles for a float64 and for a lane vector, with the same IEEE operations in the
# same order (numba without fast-math: LLVM neither reassociates nor fuses them into FMAs). Their numbers
# depend on neither the CPU nor the C library (``evaluation.math=portable``; lanes_fast uses them too);
# at most 2 ulp from glibc's (:func:`plasticrl.kernels.simd.math.approximation_errors`).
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
LIBM, PORTABLE = 0, 1  # the scalar kernels' ``mc``: the C library's functions, or the portable ones


@njit(**_NJ)
def exp_pos(z):
    """``exp(z)`` for ``0 <= z <= 41`` (Cephes exp: reduction by ln 2, a (2,3) rational)."""
    px = floor(_LOG2E * z + 0.5)
    z = z - px * _EXP_C1
    z = z - px * _EXP_C2
    xx = z * z
    p = z * ((_EXP_P[0] * xx + _EXP_P[1]) * xx + _EXP_P[2])
    q = ((_EXP_Q[0] * xx + _EXP_Q[1]) * xx + _EXP_Q[2]) * xx + _EXP_Q[3]
    z = p / (q - p)
    z = 1.0 + 2.0 * z
    return z * pow2(px)


@njit(**_NJ)
def p_tanh(x):
    """tanh: ``x + x^3 P(x^2)/Q(x^2)`` for ``|x| <= 0.625``, else ``1 - 2/(exp(2|x|) + 1)``."""
    a = fabs(x)
    a = where(a > TANH_SATURATE, TANH_SATURATE, a)
    big = 1.0 - 2.0 / (exp_pos(2.0 * a) + 1.0)
    big = where(x < 0.0, -big, big)
    s = x * x
    p = (_TANH_P[0] * s + _TANH_P[1]) * s + _TANH_P[2]
    q = ((s + _TANH_Q[0]) * s + _TANH_Q[1]) * s + _TANH_Q[2]
    small = where(s == 0.0, x, x + x * s * (p / q))  # (x * x underflowed: tanh x = x, the sign of -0.0 kept)
    return where(a > 0.625, big, small)


@njit(**_NJ)
def p_sincos(x):
    """``(sin x, cos x)`` (Cephes: reduction by pi/4 in three parts, degree-6 polynomials)."""
    ax = fabs(x)
    y = floor(ax * _FOPI)
    y = where(y - 2.0 * floor(y * 0.5) == 1.0, y + 1.0, y)  # to an even octant
    j = y - 8.0 * floor(y * 0.125)  # 0, 2, 4 or 6
    z = ((ax - y * _DP1) - y * _DP2) - y * _DP3
    zz = z * z
    ps = z + z * zz * (((((_SIN[0] * zz + _SIN[1]) * zz + _SIN[2]) * zz + _SIN[3]) * zz + _SIN[4]) * zz + _SIN[5])
    pc = 1.0 - 0.5 * zz + zz * zz * (((((_COS[0] * zz + _COS[1]) * zz + _COS[2]) * zz + _COS[3]) * zz + _COS[4]) * zz
                                     + _COS[5])
    j0, j2, j4 = j == 0.0, j == 2.0, j == 4.0
    s = where(j0, ps, where(j2, pc, where(j4, -ps, -pc)))
    c = where(j0, pc, where(j2, -ps, where(j4, -pc, ps)))
    return where(x < 0.0, -s, s), c


@njit(**_NJ)
def _lane_libm(which, x, mc):
    """tanh (``which`` 0) or cos (1) lane-wise: libm once per live lane, or the portable vector form."""
    fast, T, live = mc
    if fast:
        return p_tanh(x) if which == 0 else p_sincos(x)[1]
    vstore(T, 0, x)
    for l in range(T.shape[1]):
        if live[l] >= 0:
            T[1, l] = np.tanh(T[0, l]) if which == 0 else np.cos(T[0, l])
    return vload(T, 1, x)


@njit(**_NJ)
def _lane_sincos(x, mc):
    fast, T, live = mc
    if fast:
        return p_sincos(x)
    vstore(T, 0, x)
    for l in range(T.shape[1]):
        if live[l] >= 0:
            T[1, l] = np.sin(T[0, l])
            T[2, l] = np.cos(T[0, l])
    return vload(T, 1, x), vload(T, 2, x)


@overload(niter)
def _niter(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_niter(x, mc)
    return lambda x, mc: int(x)


def _scalar_mc(mc):
    if not isinstance(mc, nbtypes.Integer):
        raise TypeError(f"a float's transcendental takes mc = LIBM or PORTABLE (an int), got {mc}")


@overload(cos)
def _cos(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_libm(1, x, mc)
    _scalar_mc(mc)
    return lambda x, mc: p_sincos(x)[1] if mc == PORTABLE else np.cos(x)


@overload(sincos)
def _sincos(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_sincos(x, mc)
    _scalar_mc(mc)
    return lambda x, mc: p_sincos(x) if mc == PORTABLE else (np.sin(x), np.cos(x))


@overload(tanh)
def _tanh(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_libm(0, x, mc)
    _scalar_mc(mc)
    return lambda x, mc: p_tanh(x) if mc == PORTABLE else np.tanh(x)
