"""Lanes: the population kernel vectorised across trials (issue 13).

The rule sweeps a policy's synapses in a fixed order, its recurrent state carried from synapse to
synapse: a serial chain of dependent divisions that bounds the *latency* of one trial. Independent
trials have no such chain between them, so here ``L`` trials (``lanes``, a build-time constant) advance
in lockstep, one per SIMD lane: every step of every lane runs the same instructions on its own
environment state, policy weights, rule state and random stream. The chain stays serial *within* a
lane; the lanes are the vector.

Layout. Every per-trial quantity is a row of a 2-D array ``[rows, L]`` with the lanes innermost and
contiguous (structure of arrays): the policy weights ``W[n_out * n_in, L]``, the environment state
``S[MAX_STATE, L]``, the physics of each lane's current level ``P[n_params, L]``, the inputs
``U[n_in, L]``, ``net``/``out`` ``[n_out, L]``, the rule's weights ``WR[n_w, L]``, Eq. 1's histories
``[n_syn * m, L]``. Rows are read and written whole by :func:`vload` / :func:`vstore` as a
:class:`LaneVec`: LLVM vectors of ``register`` doubles (4, a ymm register, by default), so the SIMD
width is chosen here rather than by LLVM's loop vectoriser (numba runs no SLP vectoriser, and LLVM
fully unrolls short constant-trip loops before its loop vectoriser sees them: plain numba loops over
the lanes come out scalar).

Refill. A lane whose episode ends resets in place and goes on. A lane whose trial ends writes its
outputs and takes the next job from one job counter shared by all threads (an atomic fetch-and-add),
so lanes do not idle while long trials finish; a lane with no job left is masked (it keeps stepping
harmlessly, writes nothing, and its per-lane libm calls are skipped). A job's numbers depend only on
the job, never on its lane, thread or neighbours: results are independent of the thread count.

Exactness (``fast=False``). Each lane performs the scalar kernel's floating-point operations in the
same order (vector ``fadd/fmul/fdiv/fabs/fcmp/select`` are lane-wise IEEE operations; numba enables no
fast-math, so LLVM neither reassociates nor fuses), and the transcendentals are libm's, called once per
live lane (``np.tanh``, ``np.cos``, ``np.sin``). So returns, steps, final weights and tie logs are
byte-identical to :func:`plasticrl.simulate.population_kernel`'s.

``fast=True`` (``lanes_fast``) replaces libm by vectorised Cephes-style approximations
(:func:`vtanh`, :func:`vsincos`, at most 2 ulp from libm: :func:`approximation_errors`). Every lane
always runs the same arithmetic (no scalar remainder path: spare lanes are padded and masked), so it
is deterministic across threads, chunkings and lane assignment, but not identical to the scalar kernel.

Only the asynchronous (ordered) rule is vectorised across trials; a synchronous rule would vectorise
across synapses instead (``docs/lanes.md``).
"""

from __future__ import annotations

import operator
from functools import lru_cache

import numba
import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.core.imputils import lower_builtin
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import intrinsic, models, register_model

from .envs.core import ACROBOT, CART_POLE, MAX_STATE, MOUNTAIN_CAR, env_reset
from .envs import acrobot as _acro
from .envs import cart_pole as _cp
from .envs import mountain_car as _mc
from .policy import ARGMAX_NET, OUTPUT_ONEHOT, OUTPUT_TANH
from .rng import randint, stream_seed
from . import rule as _rule
from .rule import PRE_CURRENT, RESET_EPISODE, RESET_STEP, RESET_SYNAPSE

_UPDATE_ASYNC = getattr(_rule, "UPDATE_ASYNC", 0)

__all__ = ["LANE_CHOICES", "LaneMask", "LaneVec", "approximation_errors", "fast_cos", "fast_sin", "fast_tanh",
           "lanes_kernel"]

LANE_CHOICES = (4, 8, 16)  # the widths measured (any width >= 1 builds)

# ---------------------------------------------------------------------------------------------------
# A vector type for numba: LaneVec(L) is an LLVM <L x double>, LaneMask(L) an <L x i1>.
# ---------------------------------------------------------------------------------------------------


REGISTER = 4  # doubles per SIMD register chunk: 4 (ymm, the default), or 8 (zmm)


class LaneVec(types.Type):
    """``n`` float64 lanes held as LLVM vectors of ``reg`` doubles (a struct of them when ``n > reg``).

    Keeping a chunk to one register's width lets the backend keep each chunk in one register (ymm by
    default: on this CPU family a ymm division has about half a zmm division's latency, and the rule's
    chain is a chain of divisions), whatever ``n`` the kernel batches."""

    def __init__(self, n, reg=REGISTER):
        self.n = int(n)
        self.reg = int(reg)
        super().__init__(name=f"LaneVec{self.n}x{self.reg}")


class LaneMask(types.Type):
    """``n`` booleans (the result of a lane-wise comparison), chunked like :class:`LaneVec`."""

    def __init__(self, n, reg=REGISTER):
        self.n = int(n)
        self.reg = int(reg)
        super().__init__(name=f"LaneMask{self.n}x{self.reg}")


def _chunks(t):
    return [(o, min(t.reg, t.n - o)) for o in range(0, t.n, t.reg)]


def _llty(t):
    elem = ir.DoubleType() if isinstance(t, LaneVec) else ir.IntType(1)
    parts = [ir.VectorType(elem, c) for _, c in _chunks(t)]
    return parts[0] if len(parts) == 1 else ir.LiteralStructType(parts)


@register_model(LaneVec)
class _VecModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _llty(fe_type))


@register_model(LaneMask)
class _MaskModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _llty(fe_type))


_I32 = ir.IntType(32)


def _parts(builder, v, t):
    if len(_chunks(t)) == 1:
        return [v]
    return [builder.extract_value(v, i) for i in range(len(_chunks(t)))]


def _join(builder, parts, t):
    if len(parts) == 1:
        return parts[0]
    agg = ir.Constant(_llty(t), ir.Undefined)
    for i, p in enumerate(parts):
        agg = builder.insert_value(agg, p, i)
    return agg


def _splat1(builder, f, c):
    vt = ir.VectorType(ir.DoubleType(), c)
    v = builder.insert_element(ir.Constant(vt, ir.Undefined), f, ir.Constant(_I32, 0))
    return builder.shuffle_vector(v, ir.Constant(vt, ir.Undefined), ir.Constant(ir.VectorType(_I32, c), [0] * c))


def _as_parts(context, builder, val, ty, t):
    """The chunks of ``val`` (a LaneVec, or a number broadcast to the LaneVec type ``t``)."""
    if isinstance(ty, LaneVec):
        return _parts(builder, val, ty)
    f = context.cast(builder, val, ty, types.float64)
    return [_splat1(builder, f, c) for _, c in _chunks(t)]


def _vec_of(*tys):
    """The one LaneVec type among the operands (numbers broadcast), or None."""
    vs = {t for t in tys if isinstance(t, LaneVec)}
    if len(vs) != 1 or not all(isinstance(t, (LaneVec, types.Number)) for t in tys):
        return None
    return vs.pop()


def _row_ptr(context, builder, aty, a, r):
    ary = context.make_array(aty)(context, builder, a)
    zero = ir.Constant(ir.IntType(64), 0)
    inds = [r] + [zero] * (aty.ndim - 1)
    return cgutils.get_item_pointer2(context, builder, data=ary.data, shape=cgutils.unpack_tuple(builder, ary.shape),
                                     strides=cgutils.unpack_tuple(builder, ary.strides), layout=aty.layout, inds=inds,
                                     wraparound=False)


def _is_rows(arr):
    return isinstance(arr, types.Array) and arr.ndim == 2 and arr.layout == "C" and arr.dtype == types.float64


def _type_of(n):
    """The LaneVec type named by a literal lane count (default register) or carried by a LaneVec witness."""
    if isinstance(n, types.IntegerLiteral):
        return LaneVec(int(n.literal_value))
    if isinstance(n, LaneVec):
        return n
    return None


@intrinsic(prefer_literal=True)
def vzero(typingctx, n, reg):
    """Zeros in ``n`` lanes, chunked by ``reg`` doubles (both literal ints): the kernel's width witness."""
    if not (isinstance(n, types.IntegerLiteral) and isinstance(reg, types.IntegerLiteral)):
        return None
    t = LaneVec(n.literal_value, reg.literal_value)

    def codegen(context, builder, sig, args):
        return _join(builder, [ir.Constant(ir.VectorType(ir.DoubleType(), c), [0.0] * c) for _, c in _chunks(t)], t)

    return t(n, reg), codegen


@intrinsic(prefer_literal=True)
def vload(typingctx, arr, row, n):
    """Row ``row`` of the C-contiguous float64 ``arr[rows, L]`` as a :class:`LaneVec`; ``n`` is a LaneVec
    of the width wanted (a witness) or a literal lane count."""
    t = _type_of(n)
    if t is None or not (_is_rows(arr) and isinstance(row, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ptr = _row_ptr(context, builder, sig.args[0], args[0], context.cast(builder, args[1], sig.args[1], types.intp))
        parts = []
        for o, c in _chunks(t):
            p = builder.gep(ptr, [ir.Constant(ir.IntType(64), o)])
            parts.append(builder.load(builder.bitcast(p, ir.VectorType(ir.DoubleType(), c).as_pointer()), align=8))
        return _join(builder, parts, t)

    return t(arr, row, n), codegen


@intrinsic
def vstore(typingctx, arr, row, v):
    """Store the :class:`LaneVec` ``v`` into row ``row`` of ``arr[rows, L]``."""
    if not (isinstance(v, LaneVec) and _is_rows(arr) and isinstance(row, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ptr = _row_ptr(context, builder, sig.args[0], args[0], context.cast(builder, args[1], sig.args[1], types.intp))
        for (o, c), part in zip(_chunks(v), _parts(builder, args[2], v)):
            p = builder.gep(ptr, [ir.Constant(ir.IntType(64), o)])
            builder.store(part, builder.bitcast(p, part.type.as_pointer()), align=8)
        return context.get_dummy_value()

    return types.none(arr, row, v), codegen


@intrinsic(prefer_literal=True)
def vsplat(typingctx, x, n):
    """``x`` (a number) in every lane; ``n`` as for :func:`vload`."""
    t = _type_of(n)
    if t is None or not isinstance(x, types.Number):
        return None

    def codegen(context, builder, sig, args):
        return _join(builder, _as_parts(context, builder, args[0], sig.args[0], t), t)

    return t(x, n), codegen


# Operators on LaneVec: typing templates and lowerings (no per-signature compiled wrappers, so they cost
# the compiler next to nothing).
_ARITH = {operator.add: "+", operator.sub: "-", operator.mul: "*", operator.truediv: "/"}
_COMPARE = {operator.lt: "<", operator.le: "<=", operator.gt: ">", operator.ge: ">=", operator.eq: "==", operator.ne: "!="}


def _register_binop(pyop, kind):
    is_cmp = kind in _COMPARE.values()

    class _Typer(AbstractTemplate):
        def generic(self, args, kws):
            if kws or len(args) != 2 or not any(isinstance(a, LaneVec) for a in args):
                return None
            t = _vec_of(*args)
            if t is None:
                return None
            return signature(LaneMask(t.n, t.reg) if is_cmp else t, *args)

    _Typer.key = pyop
    infer_global(pyop)(_Typer)

    def emit(builder, x, y):
        if kind == "+":
            return builder.fadd(x, y)
        if kind == "-":
            return builder.fsub(x, y)
        if kind == "*":
            return builder.fmul(x, y)
        if kind == "/":
            return builder.fdiv(x, y)
        if kind == "!=":  # Python's != is True for NaN: unordered-or-unequal
            return builder.fcmp_unordered("!=", x, y)
        return builder.fcmp_ordered(kind, x, y)

    def lower(context, builder, sig, args):
        t = _vec_of(*sig.args)
        xs = _as_parts(context, builder, args[0], sig.args[0], t)
        ys = _as_parts(context, builder, args[1], sig.args[1], t)
        return _join(builder, [emit(builder, x, y) for x, y in zip(xs, ys)], sig.return_type)

    for tys in ((LaneVec, LaneVec), (LaneVec, types.Number), (types.Number, LaneVec)):
        lower_builtin(pyop, *tys)(lower)


for _pyop, _kind in {**_ARITH, **_COMPARE}.items():
    _register_binop(_pyop, _kind)


def _register_unary(pyop, cls, emit):
    class _Typer(AbstractTemplate):
        def generic(self, args, kws):
            if not kws and len(args) == 1 and isinstance(args[0], cls):
                return signature(args[0], args[0])
            return None

    _Typer.key = pyop
    infer_global(pyop)(_Typer)

    def lower(context, builder, sig, args):
        t = sig.args[0]
        return _join(builder, [emit(builder, p) for p in _parts(builder, args[0], t)], t)

    lower_builtin(pyop, cls)(lower)


_register_unary(operator.neg, LaneVec, lambda b, x: b.fneg(x))
_register_unary(operator.invert, LaneMask, lambda b, m: b.not_(m))


def _register_maskop(pyop, emit):
    class _Typer(AbstractTemplate):
        def generic(self, args, kws):
            if not kws and len(args) == 2 and all(isinstance(a, LaneMask) for a in args) and args[0] == args[1]:
                return signature(args[0], *args)
            return None

    _Typer.key = pyop
    infer_global(pyop)(_Typer)

    def lower(context, builder, sig, args):
        t = sig.args[0]
        return _join(builder, [emit(builder, x, y) for x, y in zip(_parts(builder, args[0], t), _parts(builder, args[1], t))], t)

    lower_builtin(pyop, LaneMask, LaneMask)(lower)


_register_maskop(operator.and_, lambda b, x, y: b.and_(x, y))
_register_maskop(operator.or_, lambda b, x, y: b.or_(x, y))


def _unary_intrinsic(llvm_name):
    @intrinsic
    def op(typingctx, a):
        if not isinstance(a, LaneVec):
            return None

        def codegen(context, builder, sig, args):
            out = []
            for p in _parts(builder, args[0], a):
                fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(p.type, [p.type]),
                                                    f"{llvm_name}.v{p.type.count}f64")
                out.append(builder.call(fn, [p]))
            return _join(builder, out, a)

        return a(a), codegen

    return op


vabs = _unary_intrinsic("llvm.fabs")  # |x| lane-wise (what numba's scalar abs() emits: llvm.fabs)
vfloor = _unary_intrinsic("llvm.floor")


@intrinsic
def vwhere(typingctx, m, a, b):
    """Lane-wise ``a if m else b`` (``a``, ``b`` vectors or numbers)."""
    if not isinstance(m, LaneMask) or not all(isinstance(t, (LaneVec, types.Number)) for t in (a, b)):
        return None
    t = LaneVec(m.n, m.reg)
    if any(isinstance(x, LaneVec) and x != t for x in (a, b)):
        return None

    def codegen(context, builder, sig, args):
        xs = _as_parts(context, builder, args[1], sig.args[1], t)
        ys = _as_parts(context, builder, args[2], sig.args[2], t)
        ms = _parts(builder, args[0], m)
        return _join(builder, [builder.select(c, x, y) for c, x, y in zip(ms, xs, ys)], t)

    return t(m, a, b), codegen


@intrinsic
def vany(typingctx, m):
    """Whether any lane of the mask is set."""
    if not isinstance(m, LaneMask):
        return None

    def codegen(context, builder, sig, args):
        acc = None
        for p in _parts(builder, args[0], m):
            c = p.type.count
            nz = builder.icmp_unsigned("!=", builder.bitcast(p, ir.IntType(c)), ir.Constant(ir.IntType(c), 0))
            acc = nz if acc is None else builder.or_(acc, nz)
        return acc

    return types.boolean(m), codegen


@intrinsic
def _width_of(typingctx, z):
    """The lane count of a LaneVec's type, as an int."""
    if not isinstance(z, LaneVec):
        return None

    def codegen(context, builder, sig, args):
        return ir.Constant(ir.IntType(64), z.n)

    return types.int64(z), codegen


@intrinsic
def vpow2(typingctx, n):
    """``2.0 ** n`` for lanes holding integral ``n`` in the normal exponent range, built from the bits."""
    if not isinstance(n, LaneVec):
        return None

    def codegen(context, builder, sig, args):
        out = []
        for p in _parts(builder, args[0], n):
            c = p.type.count
            it = ir.VectorType(ir.IntType(64), c)
            k = builder.fptosi(p, it)
            k = builder.add(k, ir.Constant(it, [1023] * c))
            k = builder.shl(k, ir.Constant(it, [52] * c))
            out.append(builder.bitcast(k, ir.VectorType(ir.DoubleType(), c)))
        return _join(builder, out, n)

    return n(n), codegen


@intrinsic
def fetch_add(typingctx, arr, val):
    """Atomically ``old = arr[0]; arr[0] += val``; returns ``old`` (the shared job counter)."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and isinstance(val, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        v = context.cast(builder, args[1], sig.args[1], types.int64)
        return builder.atomic_rmw("add", ary.data, v, "seq_cst")

    return types.int64(arr, val), codegen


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
def _libm(which, x):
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
        got, ref = _apply(which, x), _libm(which, x)
        err = np.abs(got - ref)
        ulp = np.spacing(np.maximum(np.abs(ref), np.finfo(float).tiny))
        out[name] = {"max_abs": float(err.max()), "max_ulp": float((err / ulp).max()), "exact_share": float(np.mean(err == 0)),
                     "range": (float(x.min()), float(x.max())), "points": int(x.shape[0])}
    return out


# ---------------------------------------------------------------------------------------------------
# The lane kernel. Every helper takes ``z`` (a LaneVec of the kernel's width: its type carries ``L``)
# and is compiled once per width, shared by all specs; the switches are plain ints.
# ---------------------------------------------------------------------------------------------------

# rows of the per-lane scratch array X[N_X, L]
X_Y, X_TOTAL, X_R, X_DONE, X_A, X_NB, X_BEST, X_TA, X_TS, X_TC = range(10)
N_X = 10
_NJ = dict(error_model="numpy")


@njit(**_NJ)
def _forward(z, FAST, W, U, NET, OUT, n_out, n_in, job):
    """``NET = W U`` in the scalar loop's order (``0.0 + w0 u0 + w1 u1 + ...``), ``OUT = tanh(NET)``
    (libm per live lane, or :func:`vtanh`)."""
    for j in range(n_out):
        acc = vsplat(0.0, z)
        for k in range(n_in):
            acc = acc + vload(W, j * n_in + k, z) * vload(U, k, z)
        vstore(NET, j, acc)
        if FAST:
            vstore(OUT, j, vtanh(acc))
    if not FAST:
        L = NET.shape[1]
        for j in range(n_out):
            for l in range(L):
                if job[l] >= 0:
                    OUT[j, l] = np.tanh(NET[j, l])


@njit(**_NJ)
def _activation(z, OUTPUT, OUT, a, n_out):
    """The output layer after the choice ``a`` (:func:`plasticrl.policy.output_activation`)."""
    if OUTPUT != OUTPUT_TANH:
        for j in range(n_out):
            won = a == float(j)
            if OUTPUT == OUTPUT_ONEHOT:
                vstore(OUT, j, vwhere(won, 1.0, 0.0))
            else:
                vstore(OUT, j, vwhere(won, vload(OUT, j, z), 0.0))


@njit(**_NJ)
def _presynaptic(z, PRE, SRC, OUTV, PREV, d, n_in, n_out):
    """:func:`plasticrl.rule.presynaptic`: ``PREV = SRC``, recurrent columns from ``OUTV`` under ``current``."""
    for k in range(n_in):
        vstore(PREV, k, vload(SRC, k, z))
    if PRE == PRE_CURRENT:
        for j in range(n_out):
            vstore(PREV, d + 1 + j, vload(OUTV, j, z))


@njit(**_NJ)
def _argmax(z, V, n_out):
    """Per lane: the largest value, how many share it, and the first index holding it
    (:func:`plasticrl.policy.best_count` and ``nth_best(v, best, 0)``)."""
    best = vload(V, 0, z)
    nb = vsplat(1.0, z)
    for j in range(1, n_out):
        vj = vload(V, j, z)
        gt = vj > best
        eq = vj == best
        best = vwhere(gt, vj, best)
        nb = vwhere(gt, 1.0, vwhere(eq, nb + 1.0, nb))
    a = vsplat(0.0, z)
    for j in range(n_out - 1, -1, -1):
        a = vwhere(vload(V, j, z) == best, float(j), a)
    return best, nb, a


@njit(**_NJ)
def _first_argmax(z, V, n_out):
    """:func:`plasticrl.policy.first_argmax` per lane."""
    bv = vload(V, 0, z)
    bi = vsplat(0.0, z)
    for j in range(1, n_out):
        vj = vload(V, j, z)
        gt = vj > bv
        bi = vwhere(gt, float(j), bi)
        bv = vwhere(gt, vj, bv)
    return bi


@njit(**_NJ)
def _cos(v, FAST, X, job):
    """cos lane-wise: :func:`vcos` (fast), or libm's ``np.cos`` once per live lane (exact)."""
    if FAST:
        return vcos(v)
    vstore(X, X_TA, v)
    for l in range(X.shape[1]):
        if job[l] >= 0:
            X[X_TC, l] = np.cos(X[X_TA, l])
    return vload(X, X_TC, v)


@njit(**_NJ)
def _sincos(v, FAST, X, job):
    """(sin, cos) lane-wise: :func:`vsincos` (fast), or libm's ``np.sin`` / ``np.cos`` per live lane."""
    if FAST:
        return vsincos(v)
    vstore(X, X_TA, v)
    for l in range(X.shape[1]):
        if job[l] >= 0:
            X[X_TS, l] = np.sin(X[X_TA, l])
            X[X_TC, l] = np.cos(X[X_TA, l])
    return vload(X, X_TS, v), vload(X, X_TC, v)


@njit(**_NJ)
def _mc_step(z, FAST, S, P, X, job):
    """Mountain car's ``step`` (:mod:`plasticrl.envs.mountain_car`) on all lanes, the same operations."""
    x = vload(S, 0, z)
    v = vload(S, 1, z)
    a = vload(X, X_A, z)
    throttle = 2.0 * a / (vload(P, _mc.N_ACT, z) - 1.0) - 1.0
    cs = _cos(3.0 * x, FAST, X, job)
    v = v + (throttle * vload(P, _mc.FORCE, z) - vload(P, _mc.GRAVITY, z) * cs)
    vmax = vload(P, _mc.MAX_SPEED, z)
    v = vwhere(v > vmax, vmax, vwhere(v < -vmax, -vmax, v))
    x = x + v
    lo = vload(P, _mc.MIN_POS, z)
    hi = vload(P, _mc.MAX_POS, z)
    x = vwhere(x < lo, lo, vwhere(x > hi, hi, x))
    v = vwhere((x == lo) & (v < 0.0), 0.0, v)
    vstore(S, 0, x)
    vstore(S, 1, v)
    goal_pos = vload(P, _mc.GOAL_POS, z)
    incl = vload(P, _mc.GOAL_INCL, z) != 0.0
    goal = (incl & (x >= goal_pos)) | (~incl & (x > goal_pos))
    pen = vload(P, _mc.VP_PENALTY, z)
    penalised = (pen != 0.0) & (vabs(v) > vload(P, _mc.VP_THRESH, z))
    vstore(X, X_R, vwhere(goal, vwhere(penalised, pen, 0.0), -1.0))
    vstore(X, X_DONE, vwhere(goal, 1.0, 0.0))


@njit(**_NJ)
def _acro_accel(t1, t2, dt1, dt2, a, P, FAST, X, job):
    """:func:`plasticrl.envs.acrobot._accel` on vectors, the same operations in the same order."""
    m1 = vload(P, _acro.M1, t1)
    m2 = vload(P, _acro.M2, t1)
    l1 = vload(P, _acro.L1, t1)
    lc1 = vload(P, _acro.LC1, t1)
    lc2 = vload(P, _acro.LC2, t1)
    g = vload(P, _acro.G, t1)
    i1 = vload(P, _acro.I1, t1)
    i2 = vload(P, _acro.I2, t1)
    s2, c2 = _sincos(t2, FAST, X, job)
    d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2
    d2 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2
    phi2 = m2 * lc2 * g * _cos(t1 + t2 - np.pi / 2.0, FAST, X, job)
    phi1 = (
        -m2 * l1 * lc2 * dt2 * dt2 * s2
        + vload(P, _acro.CORIOLIS, t1) * 2.0 * m2 * l1 * lc2 * dt2 * dt1 * s2
        + (m1 * lc1 + m2 * l1) * g * _cos(t1 - np.pi / 2.0, FAST, X, job)
        + phi2
    )
    ddt2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * dt1 * dt1 * s2 - phi2) / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1)
    ddt1 = -(d2 * ddt2 + phi1) / d1
    return ddt1, ddt2


@njit(**_NJ)
def _vclip(x, m):
    return vwhere(x > m, m, vwhere(x < -m, -m, x))


@njit(**_NJ)
def _vwrap(x):
    """:func:`plasticrl.envs.acrobot._wrap` per lane (each lane loops as often as its scalar loop)."""
    two_pi = 2.0 * np.pi
    while vany((x > np.pi) & (x < np.inf)):  # (an infinite angle would never leave the scalar loop either)
        x = vwhere(x > np.pi, x - two_pi, x)
    while vany((x < -np.pi) & (x > -np.inf)):
        x = vwhere(x < -np.pi, x + two_pi, x)
    return x


@njit(**_NJ)
def _acro_step(z, FAST, S, P, X, job, max_sub):
    """:func:`plasticrl.envs.acrobot.step` on vectors, the same operations in the same order (libm per live
    lane unless fast); the per-lane integrator switches are masks."""
    a = vload(P, _acro.TORQUE, z) * (2.0 * vload(X, X_A, z) / (vload(P, _acro.N_ACT, z) - 1.0) - 1.0)
    t1 = vload(S, 0, z)
    t2 = vload(S, 1, z)
    w1 = vload(S, 2, z)
    w2 = vload(S, 3, z)
    integ = vload(P, _acro.INTEGRATOR, z)
    mv1 = vload(P, _acro.MAXV1, z)
    mv2 = vload(P, _acro.MAXV2, z)
    rk = integ == 0.0
    n1 = t1
    n2 = t2
    nw1 = w1
    nw2 = w2
    if vany(rk):
        h = vload(P, _acro.DT, z)
        k1a, k1b = _acro_accel(t1, t2, w1, w2, a, P, FAST, X, job)
        k2t1 = w1 + 0.5 * h * k1a
        k2t2 = w2 + 0.5 * h * k1b
        k2a, k2b = _acro_accel(t1 + 0.5 * h * w1, t2 + 0.5 * h * w2, k2t1, k2t2, a, P, FAST, X, job)
        k3t1 = w1 + 0.5 * h * k2a
        k3t2 = w2 + 0.5 * h * k2b
        k3a, k3b = _acro_accel(t1 + 0.5 * h * k2t1, t2 + 0.5 * h * k2t2, k3t1, k3t2, a, P, FAST, X,
                               job)
        k4t1 = w1 + h * k3a
        k4t2 = w2 + h * k3b
        k4a, k4b = _acro_accel(t1 + h * k3t1, t2 + h * k3t2, k4t1, k4t2, a, P, FAST, X, job)
        n1 = vwhere(rk, t1 + h / 6.0 * (w1 + 2.0 * k2t1 + 2.0 * k3t1 + k4t1), n1)
        n2 = vwhere(rk, t2 + h / 6.0 * (w2 + 2.0 * k2t2 + 2.0 * k3t2 + k4t2), n2)
        nw1 = vwhere(rk, _vclip(w1 + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a), mv1), nw1)
        nw2 = vwhere(rk, _vclip(w2 + h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b), mv2), nw2)
    eu = ~rk
    if vany(eu):
        semi = integ == 2.0
        nsub = vfloor(vload(P, _acro.SUBSTEPS, z))
        h = vload(P, _acro.DT, z) / nsub
        e1 = t1
        e2 = t2
        ew1 = w1
        ew2 = w2
        for i in range(max_sub):
            live = nsub > float(i)
            acc1, acc2 = _acro_accel(e1, e2, ew1, ew2, a, P, FAST, X, job)
            sw1 = ew1 + h * acc1
            sw2 = ew2 + h * acc2
            s1 = vwhere(semi, e1 + h * sw1, e1 + h * ew1)
            s2 = vwhere(semi, e2 + h * sw2, e2 + h * ew2)
            sw1 = vwhere(semi, sw1, _vclip(sw1, mv1))
            sw2 = vwhere(semi, sw2, _vclip(sw2, mv2))
            e1 = vwhere(live, s1, e1)
            e2 = vwhere(live, s2, e2)
            ew1 = vwhere(live, sw1, ew1)
            ew2 = vwhere(live, sw2, ew2)
        n1 = vwhere(eu, e1, n1)
        n2 = vwhere(eu, e2, n2)
        nw1 = vwhere(eu, _vclip(ew1, mv1), nw1)
        nw2 = vwhere(eu, _vclip(ew2, mv2), nw2)
    lim = vload(P, _acro.ANGLE_LIMITS, z) != 0.0
    out2 = vabs(n2) > np.pi
    out1 = vabs(n1) > np.pi
    nw2 = vwhere(lim & out2, 0.0, nw2)
    nw1 = vwhere(lim & out1, 0.0, nw1)
    t1 = vwhere(lim, vwhere(out1, vwhere(n1 > 0.0, np.pi, -np.pi), n1), _vwrap(n1))
    t2 = vwhere(lim, vwhere(out2, vwhere(n2 > 0.0, np.pi, -np.pi), n2), _vwrap(n2))
    vstore(S, 0, t1)
    vstore(S, 1, t2)
    vstore(S, 2, nw1)
    vstore(S, 3, nw2)
    goal = -_cos(t1, FAST, X, job) - _cos(t1 + t2, FAST, X, job) > vload(P, _acro.L1, z)
    vstore(X, X_R, vwhere(goal, 0.0, -1.0))
    vstore(X, X_DONE, vwhere(goal, 1.0, 0.0))


@njit(**_NJ)
def _cp_accel(theta, theta_dot, force, P, FAST, X, job):
    """:func:`plasticrl.envs.cart_pole._accel` on vectors, the same operations in the same order."""
    mp = vload(P, _cp.MPOLE, theta)
    hl = vload(P, _cp.HALF_LEN, theta)
    total = vload(P, _cp.MCART, theta) + mp
    pml = mp * hl
    s, c = _sincos(theta, FAST, X, job)
    temp = (force + pml * theta_dot * theta_dot * s) / total
    thetaacc = (vload(P, _cp.GRAV, theta) * s - c * temp) / (hl * (4.0 / 3.0 - mp * c * c / total))
    xacc = temp - pml * thetaacc * c / total
    return xacc, thetaacc


@njit(**_NJ)
def _cp_step(z, FAST, S, P, X, job, max_sub):
    """:func:`plasticrl.envs.cart_pole.step` on vectors, the same operations in the same order (libm per
    live lane unless fast); the integrator switch is a mask."""
    f = vload(P, _cp.FORCE, z) * (2.0 * vload(X, X_A, z) / (vload(P, _cp.N_ACT, z) - 1.0) - 1.0)
    x = vload(S, 0, z)
    xd = vload(S, 1, z)
    th = vload(S, 2, z)
    thd = vload(S, 3, z)
    nsub = vfloor(vload(P, _cp.SUBSTEPS, z))
    h = vload(P, _cp.DT, z) / nsub
    rk = vload(P, _cp.INTEGRATOR, z) == 0.0
    any_rk = vany(rk)
    for i in range(max_sub):
        live = nsub > float(i)
        a1, b1 = _cp_accel(th, thd, f, P, FAST, X, job)
        x2 = x + h * xd  # Euler
        xd2 = xd + h * a1
        th2 = th + h * thd
        thd2 = thd + h * b1
        if any_rk:
            a2, b2 = _cp_accel(th + 0.5 * h * thd, thd + 0.5 * h * b1, f, P, FAST, X, job)
            a3, b3 = _cp_accel(th + 0.5 * h * (thd + 0.5 * h * b1), thd + 0.5 * h * b2, f, P, FAST, X, job)
            a4, b4 = _cp_accel(th + h * (thd + 0.5 * h * b2), thd + h * b3, f, P, FAST, X, job)
            x2 = vwhere(rk, x + h / 6.0 * (xd + 2.0 * (xd + 0.5 * h * a1) + 2.0 * (xd + 0.5 * h * a2) + (xd + h * a3)), x2)
            th2 = vwhere(rk, th + h / 6.0 * (thd + 2.0 * (thd + 0.5 * h * b1) + 2.0 * (thd + 0.5 * h * b2) + (thd + h * b3)),
                         th2)
            xd2 = vwhere(rk, xd + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4), xd2)
            thd2 = vwhere(rk, thd + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4), thd2)
        x = vwhere(live, x2, x)
        xd = vwhere(live, xd2, xd)
        th = vwhere(live, th2, th)
        thd = vwhere(live, thd2, thd)
    vstore(S, 0, x)
    vstore(S, 1, xd)
    vstore(S, 2, th)
    vstore(S, 3, thd)
    xt = vload(P, _cp.X_THR, z)
    tt = vload(P, _cp.TH_THR, z)
    fail = (x < -xt) | (x > xt) | (th < -tt) | (th > tt)
    vstore(X, X_R, vwhere(fail, vload(P, _cp.FAIL_R, z), 1.0))
    vstore(X, X_DONE, vwhere(fail, 1.0, 0.0))


@njit(**_NJ)
def vsquash(x):
    """:func:`plasticrl.rule.squash` lane-wise, the same operations: ``8x / (1 + |x|)``."""
    return 8.0 * x / (1.0 + vabs(x))


@njit(**_NJ)
def _sweep3(z, RESET, W, WR, PREV, OUT, rows, cols, n_in, rs, y):
    """:func:`plasticrl.rule.sweep_eq3` on all lanes: serial over synapses, vector over lanes."""
    c = vload(WR, 3, z) * rs + vload(WR, 4, z)
    w0 = vload(WR, 0, z)
    w1 = vload(WR, 1, z)
    w2 = vload(WR, 2, z)
    w5 = vload(WR, 5, z)
    each = RESET == RESET_SYNAPSE
    zero = vsplat(0.0, z)
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if each:
            y = zero
        wv = vload(W, idx, z)
        x = w0 * vload(PREV, k, z) + w1 * vload(OUT, j, z) + w2 * wv + c + w5 * y
        y = vsquash(x)
        vstore(W, idx, wv + y)
    return y


@njit(**_NJ)
def _sweep2(z, RESET, W, WR, PREN, OUTN, PREV, OUT, rows, cols, n_in, rs, y):
    """:func:`plasticrl.rule.sweep_eq2` on all lanes."""
    c = vload(WR, 5, z) * rs + vload(WR, 6, z)
    w0 = vload(WR, 0, z)
    w1 = vload(WR, 1, z)
    w2 = vload(WR, 2, z)
    w3 = vload(WR, 3, z)
    w4 = vload(WR, 4, z)
    w7 = vload(WR, 7, z)
    each = RESET == RESET_SYNAPSE
    zero = vsplat(0.0, z)
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if each:
            y = zero
        wv = vload(W, idx, z)
        x = (w0 * vload(PREN, k, z) + w1 * vload(OUTN, j, z) + w2 * vload(PREV, k, z) + w3 * vload(OUT, j, z) + w4 * wv
             + c + w7 * y)
        y = vsquash(x)
        vstore(W, idx, wv + y)
    return y


@njit(**_NJ)
def _sweep1(z, RESET, m, W, WR, PREN, OUTN, PREV, OUT, HP, HQ, HT, HR, rows, cols, n_in, rs, y):
    """:func:`plasticrl.rule.push_history` then :func:`plasticrl.rule.sweep_eq1` on all lanes."""
    n_syn = rows.shape[0]
    for s in range(n_syn):
        base = s * m
        for lag in range(m - 1, 0, -1):
            vstore(HP, base + lag, vload(HP, base + lag - 1, z))
            vstore(HQ, base + lag, vload(HQ, base + lag - 1, z))
            vstore(HT, base + lag, vload(HT, base + lag - 1, z))
        vstore(HP, base, vload(PREV, cols[s], z))
        vstore(HQ, base, vload(OUT, rows[s], z))
        vstore(HT, base, vload(W, rows[s] * n_in + cols[s], z))
    for lag in range(m - 1, 0, -1):
        vstore(HR, lag, vload(HR, lag - 1, z))
    vstore(HR, 0, rs)
    rterm = vsplat(0.0, z)
    for lag in range(m):
        rterm = rterm + vload(WR, 3 * m + 2 + lag, z) * vload(HR, lag, z)
    c = rterm + vload(WR, 4 * m + 2, z)
    wy = vload(WR, 4 * m + 3, z)
    wpn = vload(WR, 0, z)
    wqn = vload(WR, m + 1, z)
    each = RESET == RESET_SYNAPSE
    zero = vsplat(0.0, z)
    for s in range(n_syn):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        x = wpn * vload(PREN, k, z) + wqn * vload(OUTN, j, z) + c + wy * (zero if each else y)
        base = s * m
        for lag in range(m):
            x = x + (vload(WR, 1 + lag, z) * vload(HP, base + lag, z) + vload(WR, m + 2 + lag, z) * vload(HQ, base + lag, z)
                     + vload(WR, 2 * m + 2 + lag, z) * vload(HT, base + lag, z))
        y = vsquash(x)
        vstore(W, idx, vload(W, idx, z) + y)
    return y


@njit(**_NJ)
def _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, reset_policy):
    """Lane ``l`` starts its episode ``ep[l]``: the scalar trial's episode prologue, for one lane.
    ``F``, ``I``: the lane machine's float and int arrays (:func:`_lane_worker`)."""
    W, WR, S, P, OPREV, X, HP, HQ, HT, HR = F
    job, ep, lvl, t, t_trial, n_tie = I
    levels = task.levels
    lv = (ep[l] // task.block) % levels.shape[0]
    lvl[l] = lv
    params = levels[lv]
    for i in range(params.shape[0]):
        P[i, l] = params[i]
    for i in range(MAX_STATE):
        st[i] = S[i, l]
    env_reset(FAMILY, st, params)
    for i in range(MAX_STATE):
        S[i, l] = st[i]
    n_out = OPREV.shape[0]
    if reset_policy:
        for j in range(n_out):
            OPREV[j, l] = 0.0
    if RESET == RESET_EPISODE:
        X[X_Y, l] = 0.0
    if FORM == 1:
        for s in range(HP.shape[0]):
            HP[s, l] = 0.0
            HQ[s, l] = 0.0
            HT[s, l] = 0.0
        for s in range(HR.shape[0]):
            HR[s, l] = 0.0
    obs_idx, center, half = task.obs_idx, task.obs_center, task.obs_half
    d = obs_idx.shape[0]
    for k in range(d):
        i = obs_idx[k]
        U[k, l] = (S[i, l] - center[i]) / half[i]
    U[d, l] = 1.0
    for j in range(n_out):
        U[d + 1 + j, l] = OPREV[j, l]
    X[X_TOTAL, l] = 0.0
    t[l] = 0


@njit(**_NJ)
def _take_job(FAMILY, FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule, job_trial, seed):
    """Lane ``l`` takes the next job of the shared list, or is masked when none is left; True if it took one."""
    W, WR, S, P, OPREV, X, HP, HQ, HT, HR = F
    job, ep, lvl, t, t_trial, n_tie = I
    j = fetch_add(counter, 1)
    if j >= job_row.shape[0]:
        job[l] = -1
        return False
    job[l] = j
    for s in range(W.shape[0]):
        W[s, l] = rule.init_weight
    w = W_rules[job_row[j]]
    for i in range(WR.shape[0]):
        WR[i, l] = w[i]
    rng[l] = stream_seed(seed, job_rule[j], job_trial[j])
    for i in range(MAX_STATE):
        S[i, l] = 0.0
    for i in range(OPREV.shape[0]):
        OPREV[i, l] = 0.0
    X[X_Y, l] = 0.0
    ep[l] = 0
    t_trial[l] = 0
    n_tie[l] = 0
    _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, rule.reset_policy_state)
    return True


@njit(**_NJ)
def _lane_worker(sw, z, task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts, n_scripts, returns,
                 steps, final, logs, n_logs, counter):
    """One thread's lane machine: ``L`` trials in lockstep (``z``'s width), refilled from the shared job
    counter until it runs dry. ``sw``: (family, form, argmax, pre_mode, rule_reset, output, fast)."""
    FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, FAST = sw
    L = _width_of(z)
    n_out = task.n_actions
    obs_idx, obs_center, obs_half = task.obs_idx, task.obs_center, task.obs_half
    rows, cols = rule.rows, rule.cols
    d = obs_idx.shape[0]
    n_in = d + 1 + n_out
    n_syn = rows.shape[0]
    m = rule.window if FORM == 1 else 1
    levels = task.levels
    max_steps, reward_scale = task.max_steps, task.reward_scale
    max_log = logs.shape[1]
    max_sub = 1
    if FAMILY != MOUNTAIN_CAR:
        sub_col = _acro.SUBSTEPS if FAMILY == ACROBOT else _cp.SUBSTEPS
        for i in range(levels.shape[0]):
            max_sub = max(max_sub, int(levels[i, sub_col]))

    W = np.zeros((n_out * n_in, L))
    WR = np.zeros((W_rules.shape[1], L))
    S = np.zeros((MAX_STATE, L))
    P = np.zeros((levels.shape[1], L))
    U = np.zeros((n_in, L))
    UN = np.zeros((n_in, L))
    PREV = np.zeros((n_in, L))
    PREN = np.zeros((n_in, L))
    NET = np.zeros((n_out, L))
    OUT = np.zeros((n_out, L))
    NETN = np.zeros((n_out, L))
    OUTN = np.zeros((n_out, L))
    OPREV = np.zeros((n_out, L))
    n_hist = n_syn * m if FORM == 1 else 1
    HP = np.zeros((n_hist, L))
    HQ = np.zeros((n_hist, L))
    HT = np.zeros((n_hist, L))
    HR = np.zeros((m, L))
    X = np.zeros((N_X, L))
    st = np.zeros(MAX_STATE)
    job = np.full(L, -1, dtype=np.int64)
    ep = np.zeros(L, dtype=np.int64)
    lvl = np.zeros(L, dtype=np.int64)
    t = np.zeros(L, dtype=np.int64)
    t_trial = np.zeros(L, dtype=np.int64)
    n_tie = np.zeros(L, dtype=np.int64)
    rng = np.zeros(L, dtype=np.uint64)
    F = (W, WR, S, P, OPREV, X, HP, HQ, HT, HR)
    I = (job, ep, lvl, t, t_trial, n_tie)

    n_active = 0
    for l in range(L):
        if _take_job(FAMILY, FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule, job_trial,
                     seed):
            n_active += 1
        else:  # a spare lane (fewer jobs than lanes) steps harmlessly from a fresh start, writing nothing
            for s in range(n_out * n_in):
                W[s, l] = rule.init_weight
            _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, True)

    while n_active > 0:
        # the policy on [obs_t, 1, o_{t-1}], the argmax and its ties
        _forward(z, FAST, W, U, NET, OUT, n_out, n_in, job)
        V = NET if ARGMAX == ARGMAX_NET else OUT
        best, nb, a = _argmax(z, V, n_out)
        if vany(nb > 1.0):  # per lane: the script's choice or a draw from the lane's own stream
            vstore(X, X_A, a)
            vstore(X, X_NB, nb)
            vstore(X, X_BEST, best)
            for l in range(L):
                jj = job[l]
                if jj < 0 or X[X_NB, l] <= 1.0:
                    continue
                n_best = int(X[X_NB, l])
                q = n_tie[l]
                pick = scripts[jj, q] if q < n_scripts[jj] else randint(rng[l:l + 1], n_best)
                if q < max_log:
                    logs[jj, q, 0] = t_trial[l]
                    logs[jj, q, 1] = n_best
                    logs[jj, q, 2] = pick
                n_tie[l] = q + 1
                bl = X[X_BEST, l]
                choice = 0
                for jv in range(n_out):
                    if V[jv, l] == bl:
                        if pick == 0:
                            choice = jv
                            break
                        pick -= 1
                X[X_A, l] = float(choice)
            a = vload(X, X_A, z)
        else:
            vstore(X, X_A, a)
        _activation(z, OUTPUT, OUT, a, n_out)

        # the environment
        if FAMILY == MOUNTAIN_CAR:
            _mc_step(z, FAST, S, P, X, job)
        elif FAMILY == ACROBOT:
            _acro_step(z, FAST, S, P, X, job, max_sub)
        else:
            _cp_step(z, FAST, S, P, X, job, max_sub)
        r = vload(X, X_R, z)
        vstore(X, X_TOTAL, vload(X, X_TOTAL, z) + r)
        rs = r / reward_scale
        for l in range(L):
            t[l] += 1
            t_trial[l] += 1

        # [obs_{t+1}, 1, o_t], the presynaptic values, the rule's ordered sweep
        for k in range(d):
            i = obs_idx[k]
            vstore(UN, k, (vload(S, i, z) - obs_center[i]) / obs_half[i])
        vstore(UN, d, vsplat(1.0, z))
        for j in range(n_out):
            vstore(UN, d + 1 + j, vload(OUT, j, z))
        _presynaptic(z, PRE, U, OUT, PREV, d, n_in, n_out)
        y = vload(X, X_Y, z)
        if RESET == RESET_STEP:
            y = vsplat(0.0, z)
        if FORM == 3:
            y = _sweep3(z, RESET, W, WR, PREV, OUT, rows, cols, n_in, rs, y)
        else:  # Eq. 1/2's look-ahead: the policy on the new input through the unmodified weights
            _forward(z, FAST, W, UN, NETN, OUTN, n_out, n_in, job)
            bi = _first_argmax(z, NETN if ARGMAX == ARGMAX_NET else OUTN, n_out)
            _activation(z, OUTPUT, OUTN, bi, n_out)
            _presynaptic(z, PRE, UN, OUTN, PREN, d, n_in, n_out)
            if FORM == 2:
                y = _sweep2(z, RESET, W, WR, PREN, OUTN, PREV, OUT, rows, cols, n_in, rs, y)
            else:
                y = _sweep1(z, RESET, m, W, WR, PREN, OUTN, PREV, OUT, HP, HQ, HT, HR, rows, cols, n_in, rs, y)
        vstore(X, X_Y, y)

        # next input; a lane whose episode ended starts the next one, or its next job
        U, UN = UN, U
        for l in range(L):
            if X[X_DONE, l] == 0.0 and t[l] < max_steps:
                continue
            jj = job[l]
            if jj < 0:  # a masked lane: keep it stepping harmlessly
                _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, True)
                continue
            for j in range(n_out):
                OPREV[j, l] = OUT[j, l]
            e = ep[l]
            returns[jj, e] = X[X_TOTAL, l]
            steps[jj, e] = t[l]
            ep[l] = e + 1
            if e + 1 < n_episodes:
                _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, rule.reset_policy_state)
                continue
            for s in range(n_out * n_in):
                final[jj, s] = W[s, l]
            n_logs[jj] = n_tie[l] if n_tie[l] <= max_log else -1
            if not _take_job(FAMILY, FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule,
                             job_trial, seed):
                n_active -= 1
                _episode_start(FAMILY, FORM, RESET, l, F, I, U, st, task, True)


@lru_cache(maxsize=None)
def _lanes_entry(L: int, FAST: int, R: int):
    """The parallel entry of width ``L`` (compiled once per width and mode, cached on disk; the closure
    captures only ints). The spec's switches arrive as a runtime tuple ``sw``, so every spec shares
    this one compiled kernel: compiling the lane machine once per spec would cost a full LLVM
    optimisation of it for each (about 10 s), for branches that are never mispredicted."""
    NW = max(1, int(numba.config.NUMBA_NUM_THREADS))  # workers; those past the running threads find no job left

    @njit(parallel=True, cache=True, error_model="numpy")
    def run(sw, task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts, n_scripts, returns, steps,
            final, logs, n_logs):
        J = job_row.shape[0]
        if J == 0:
            return
        if n_episodes <= 0:
            for j in range(J):
                for s in range(final.shape[1]):
                    final[j, s] = rule.init_weight
                n_logs[j] = 0
            return
        counter = np.zeros(1, dtype=np.int64)
        swf = (sw[0], sw[1], sw[2], sw[3], sw[4], sw[5], FAST)
        for w in prange(min(NW, J)):
            _lane_worker(swf, vzero(L, R), task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts,
                         n_scripts, returns, steps, final, logs, n_logs, counter)

    return run


@lru_cache(maxsize=None)
def lanes_kernel(spec, lanes: int = 8, fast: bool = False, register: int = REGISTER):
    """The lane-batched population kernel for ``spec`` (a :class:`plasticrl.simulate.KernelSpec`).

    A drop-in replacement of :func:`plasticrl.simulate.population_kernel`: the returned
    ``kernel(task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts, n_scripts,
    returns, steps, final, logs, n_logs)`` takes the same arguments, fills the same outputs and, with
    ``fast=False``, gives byte-identical numbers. ``lanes`` trials run in lockstep per thread (one
    vector lane each); every thread pulls jobs from one shared counter, so results never depend on the
    thread count. ``fast=True`` (lanes_fast) uses vectorised approximations of tanh/cos/sin:
    deterministic, not identical to the scalar kernel (``docs/lanes.md``). ``register``: doubles per
    SIMD register chunk (4 = ymm, measured faster here than 8 = zmm).

    The numba kernel behind it (``kernel.numba``; the lane machine is ``plasticrl.lanes._lane_worker``,
    for ``inspect_asm``) is compiled once per ``(lanes, fast, register)``, cached on disk, and shared by
    all specs, whose switches it takes as a runtime tuple; ``kernel`` itself is a thin Python function.
    """
    vals = tuple(int(v) for v in spec)
    FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT = vals[:6]
    update = vals[6] if len(vals) > 6 else _UPDATE_ASYNC
    if update != _UPDATE_ASYNC:
        raise ValueError("the lanes kernel vectorises the asynchronous (ordered) rule across trials; a synchronous "
                         "rule (rule.update=sync) runs on the scalar kernel (docs/lanes.md)")
    if FORM not in (1, 2, 3):
        raise ValueError(f"the lanes kernel runs rule forms 1, 2 and 3, got form {FORM}")
    if FAMILY not in (MOUNTAIN_CAR, ACROBOT, CART_POLE):
        raise ValueError(f"unknown task family {FAMILY}")
    L = int(lanes)
    if L < 1:
        raise ValueError(f"lanes must be >= 1, got {lanes}")
    R = int(register)
    if R < 1:
        raise ValueError(f"register must be >= 1 doubles, got {register}")
    entry = _lanes_entry(L, 1 if fast else 0, R)
    sw = (FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT)

    def run_jobs(task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts, n_scripts, returns, steps,
                 final, logs, n_logs):
        entry(sw, task, rule, W_rules, job_row, job_rule, job_trial, n_episodes, seed, scripts, n_scripts, returns, steps,
              final, logs, n_logs)

    run_jobs.numba = entry
    run_jobs.spec, run_jobs.lanes, run_jobs.fast, run_jobs.register = spec, L, bool(fast), R
    run_jobs.__doc__ = f"lanes kernel (spec {tuple(vals)}, {L} lanes in chunks of {R}, {'fast' if fast else 'exact'})"
    return run_jobs
