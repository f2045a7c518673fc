"""The generic vocabulary: every equation of the package is written once in these words, and numba
compiles it for a float64 (the scalar kernel) and for a :class:`~plasticrl.simd.types.LaneVec` (the lane
kernel).

A *row* is one quantity: in the scalar kernel an entry of a 1-D array (``A[i]``), in the lane kernel a
row of a C-contiguous ``[rows, L]`` array (one value per lane). ``z`` is a witness of the width: a
``LaneVec`` in the lane kernel, anything else (a float, or the argument left out) in the scalar kernel.

* ``ld(A, i, z)`` / ``st(A, i, v)``: load / store row ``i``; ``splat(c, z)``: a constant;
* ``where(m, a, b)``: ``a if m else b`` (lane-wise select); ``anyof(m)``: any lane set; ``not_(m)``;
* ``fabs``, ``floor``; ``niter(x, mc)``: a loop count (the largest over the lanes);
* ``cos(x, mc)``, ``sincos(x, mc)``, ``tanh(x, mc)``: libm (``np.cos``, ``np.sin``, ``np.tanh``) on a float;
  on lanes, ``mc = (fast, T, live)``: libm once per live lane (``live[l] >= 0``, through the scratch
  ``T[3, L]``), or the vectorised Cephes forms when ``fast`` (:mod:`plasticrl.simd.math`).

Each lane makes the scalar code's IEEE operations in the same order, so the exact lane kernel and the
scalar kernel give byte-identical numbers. Knows nothing of tasks or rules.
"""

import numpy as np
from numba import njit
from numba.extending import overload

from .math import vcos, vsincos, vtanh
from .types import LaneMask, LaneVec, vabs, vany, vfloor, vload, vsplat, vstore, vwhere

__all__ = ["anyof", "cos", "fabs", "floor", "ld", "niter", "not_", "per_step", "sincos", "splat", "st", "tanh", "where"]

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


@njit(**_NJ)
def _lane_libm(which, x, mc):
    """tanh (``which`` 0) or cos (1) lane-wise: libm once per live lane, or the fast vector form."""
    fast, T, live = mc
    if fast:
        return vtanh(x) if which == 0 else vcos(x)
    vstore(T, 0, x)
    for l in range(T.shape[1]):
        if live[l] >= 0:
            T[1, l] = np.tanh(T[0, l]) if which == 0 else np.cos(T[0, l])
    return vload(T, 1, x)


@njit(**_NJ)
def _lane_sincos(x, mc):
    fast, T, live = mc
    if fast:
        return vsincos(x)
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


@overload(cos)
def _cos(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_libm(1, x, mc)
    return lambda x, mc: np.cos(x)


@overload(sincos)
def _sincos(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_sincos(x, mc)
    return lambda x, mc: (np.sin(x), np.cos(x))


@overload(tanh)
def _tanh(x, mc):
    if isinstance(x, LaneVec):
        return lambda x, mc: _lane_libm(0, x, mc)
    return lambda x, mc: np.tanh(x)
