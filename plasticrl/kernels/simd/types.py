"""The lane vector type for numba: ``LaneVec(n)``, ``n`` float64 lanes held as LLVM vectors, and
``LaneMask(n)``, the booleans of a lane-wise comparison; their LLVM intrinsics (row load/store, splat,
select, any, abs, floor, the exponent-bits ``2**n``) and operator overloads (``+ - * /``, comparisons,
``-``, ``~``, ``& |``), plus an atomic fetch-and-add.

Every operation is a lane-wise IEEE operation (``fadd/fmul/fdiv/fabs/fcmp/select``), so a lane rounds
exactly as the scalar code does. This module knows nothing of tasks or rules (``docs/lanes.md``).
"""

import operator

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.core.imputils import lower_builtin
from numba.core.typing.templates import AbstractTemplate, infer_global, signature
from numba.extending import intrinsic, models, register_model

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
def width_of(typingctx, z):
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
