"""The generated equations compiled without numba's front end.

The functions in ``generated_eom/`` are long straight-line bodies (up to
4,000 products and sums) of one small kind: assignments of arithmetic on
floats, reads and writes of array elements, ``sqrt``/``sin``/``cos``/
``min``/``max``, an ``if`` on an array's length and a ``for`` over a fixed
range. numba spent 2.2-2.9 s on each of the big ones (the mass matrix, the
reduced equations), almost all in its own passes (bytecode analysis, SSA,
type inference, lowering: Python walking every operation some thirty
times), and 0.2-0.4 s in LLVM; here they take 0.8-1.0 s. ``njit`` here, which the
generated files use in place of numba's, builds the same LLVM IR straight
from the function's syntax tree in one pass, with numba's own lowering of
each operation (``context.get_function``: the same instructions numba would
emit, so the results are the same to the bit), inside a one-line numba
function that calls it. That function is an ordinary numba dispatcher:
cached, callable from numba code and from Python, with numba's options
(``fastmath``, ``error_model``) applied to what it holds.

What a body may hold is checked as it is translated; anything else is a
``TypeError`` naming the line (the generated files are the only users).
Under ``NUMBA_DISABLE_JIT`` the function is left as plain Python.
"""

from __future__ import annotations

import ast
import inspect
import math
import operator
import textwrap

import numba
from numba.core import cgutils, types
from numba.cpython.builtins import do_minmax
from numba.core.typing import signature
from numba.extending import intrinsic

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv}
_COMPARE = {ast.Gt: operator.gt, ast.Lt: operator.lt, ast.GtE: operator.ge,
            ast.LtE: operator.le, ast.Eq: operator.eq, ast.NotEq: operator.ne}
_CALLS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "min": min, "max": max}


def njit(**options):
    """numba.njit's decorator for a generated function (same options)."""
    def wrap(py_func):
        if numba.config.DISABLE_JIT:
            return py_func
        return _dispatcher(py_func, options)
    return wrap


def _dispatcher(py_func, options):
    """numba's dispatcher of a one-line function that calls py_func's body
    (_intrinsic_of). The line's code object carries py_func's file, first
    line, names and arguments, so numba caches it under the names it would
    give py_func itself, keyed on the generated file."""
    code = py_func.__code__
    if code.co_flags & (inspect.CO_VARARGS | inspect.CO_VARKEYWORDS) or code.co_kwonlyargcount:
        raise TypeError(f"{py_func.__qualname__}: direct_jit takes plain positional arguments")
    names = code.co_varnames[:code.co_argcount]
    params = ", ".join(names)
    scope = {"_body": _intrinsic_of(py_func), "__name__": py_func.__module__}
    exec(compile(f"def {code.co_name}({params}):\n    _body({params})\n",
                 code.co_filename, "exec"), scope)
    func = scope[code.co_name]
    func.__code__ = func.__code__.replace(co_firstlineno=code.co_firstlineno,
                                          co_qualname=py_func.__qualname__)
    func.__qualname__ = py_func.__qualname__
    func.__doc__ = py_func.__doc__
    func.__wrapped__ = py_func      # the plain Python (the readable body)
    return numba.njit(**options)(func)


def _intrinsic_of(py_func):
    """numba intrinsic that emits py_func's body (parsed when first compiled:
    a warm run that loads the cache never reads the source)."""
    code = py_func.__code__
    arg_names = code.co_varnames[:code.co_argcount]
    where = f"{code.co_filename}:{py_func.__qualname__}"
    parsed = []

    def codegen(context, builder, sig, args):
        if not parsed:
            tree = ast.parse(textwrap.dedent(inspect.getsource(py_func)))
            parsed.append(_body_of(tree.body[0]))
        _Emitter(context, builder, dict(zip(arg_names, zip(sig.args, args))),
                 py_func.__globals__, where, code.co_firstlineno - 1).statements(parsed[0])
        return context.get_dummy_value()

    def typer(typingctx, *arg_types):
        return signature(types.none, *arg_types), codegen
    # numba's intrinsic takes its arguments by name (no *args)
    params = ", ".join(f"a{i}" for i in range(len(arg_names)))
    scope = {"typer": typer}
    exec(f"def {py_func.__name__}_body(typingctx, {params}):\n"
         f"    return typer(typingctx, {params})\n", scope)
    return intrinsic(scope[f"{py_func.__name__}_body"])


def _body_of(fdef):
    body = fdef.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]          # the docstring
    return body


class _Emitter:
    """Emits one body into builder: each local a stack slot of its first
    assigned type (LLVM's mem2reg makes registers of them, as it does of
    numba's own), each operation through numba's lowering of it."""

    def __init__(self, context, builder, arrays, globals_, where, line0):
        self.ctx, self.b = context, builder
        self.arrays = arrays                    # name -> (numba type, value)
        self.globals = globals_
        self.where, self.line0 = where, line0
        self.slots = {}                         # name -> (numba type, alloca)
        self.impls = {}

    # -- errors ---------------------------------------------------------
    def fail(self, node, what):
        raise TypeError(f"{self.where} line {self.line0 + node.lineno}: {what} "
                        "(direct_jit translates assignments, array items, + - * /, "
                        "sqrt sin cos min max, if and for over range)")

    def impl(self, fn, sig):
        key = (fn, sig)
        got = self.impls.get(key)
        if got is None:
            got = self.impls[key] = self.ctx.get_function(fn, sig)
        return got

    # -- statements -----------------------------------------------------
    def statements(self, stmts):
        for s in stmts:
            self.statement(s)

    def statement(self, s):
        if isinstance(s, ast.Assign) and len(s.targets) == 1:
            value = self.expr(s.value)
            target = s.targets[0]
            if isinstance(target, ast.Name):
                self.assign(target, target.id, value)
            elif isinstance(target, ast.Subscript):
                self.setitem(target, value)
            else:
                self.fail(s, "an assignment to something other than a name or an item")
        elif isinstance(s, ast.If):
            pred = self.truth(s.test)
            if s.orelse:
                with self.b.if_else(pred) as (then, otherwise):
                    with then:
                        self.statements(s.body)
                    with otherwise:
                        self.statements(s.orelse)
            else:
                with self.b.if_then(pred):
                    self.statements(s.body)
        elif isinstance(s, ast.For):
            self.loop(s)
        elif isinstance(s, ast.Pass):
            pass
        else:
            self.fail(s, f"a statement of kind {type(s).__name__}")

    def assign(self, node, name, value):
        ty = self.type_of(value)
        if name in self.arrays:
            self.fail(node, f"an assignment to the argument {name!r}")
        slot = self.slots.get(name)
        if slot is None:
            slot = self.slots[name] = (ty, cgutils.alloca_once(
                self.b, self.ctx.get_value_type(ty), name=name))
        elif slot[0] != ty:
            self.fail(node, f"{name!r} assigned a {ty} after a {slot[0]}")
        self.b.store(self.as_value(value), slot[1])

    def loop(self, s):
        it = s.iter
        if not (isinstance(s.target, ast.Name) and isinstance(it, ast.Call)
                and isinstance(it.func, ast.Name) and it.func.id == "range"
                and len(it.args) == 1 and not s.orelse):
            self.fail(s, "a for loop other than `for name in range(n)`")
        count = self.integer(it.args[0])
        with cgutils.for_range(self.b, count) as index:
            self.assign(s.target, s.target.id, (types.intp, index.index))
            self.statements(s.body)

    def setitem(self, target, value):
        aty, ary = self.array(target.value)
        if not aty.mutable:
            self.fail(target, f"a write into the read-only array {target.value.id!r}")
        index_ty, index = self.index(target.slice)
        v = self.cast(value, aty.dtype)
        self.impl(operator.setitem, signature(types.none, aty, index_ty, aty.dtype))(
            self.b, (ary, index, v))

    # -- expressions: (numba type, llvm value) or a Python number -----------
    def expr(self, e):
        if isinstance(e, ast.Constant):
            if type(e.value) in (int, float):
                return e.value
            self.fail(e, f"the constant {e.value!r}")
        if isinstance(e, ast.Name):
            if e.id in self.slots:
                ty, slot = self.slots[e.id]
                return ty, self.b.load(slot)
            if e.id in self.arrays:
                aty, v = self.arrays[e.id]
                if isinstance(aty, (types.Float, types.Integer)):   # a number argument
                    ty = types.float64 if isinstance(aty, types.Float) else types.intp
                    return ty, self.ctx.cast(self.b, v, aty, ty)
                self.fail(e, f"the argument {e.id!r} ({aty}) used as a number")
            value = self.globals.get(e.id)
            if type(value) in (int, float):
                return value
            self.fail(e, f"the name {e.id!r} (not assigned before, nor a number)")
        if isinstance(e, ast.BinOp):
            op = _BINARY.get(type(e.op))
            if op is None:
                self.fail(e, f"the operator {type(e.op).__name__}")
            return self.binary(op, self.expr(e.left), self.expr(e.right))
        if isinstance(e, ast.UnaryOp):
            operand = self.expr(e.operand)
            if isinstance(e.op, ast.UAdd):
                return operand
            if not isinstance(e.op, ast.USub):
                self.fail(e, f"the operator {type(e.op).__name__}")
            if not isinstance(operand, tuple):
                return -operand
            ty, v = operand
            return ty, self.impl(operator.neg, signature(ty, ty))(self.b, (v,))
        if isinstance(e, ast.Subscript):
            if (isinstance(e.value, ast.Attribute) and e.value.attr == "shape"
                    and isinstance(e.slice, ast.Constant)):
                aty, ary = self.array(e.value.value)
                shape = cgutils.unpack_tuple(
                    self.b, self.ctx.make_array(aty)(self.ctx, self.b, ary).shape)
                return types.intp, shape[e.slice.value]
            aty, ary = self.array(e.value)
            index_ty, index = self.index(e.slice)
            return aty.dtype, self.impl(operator.getitem,
                                        signature(aty.dtype, aty, index_ty))(self.b, (ary, index))
        if isinstance(e, ast.Call):
            fn = _CALLS.get(e.func.id) if isinstance(e.func, ast.Name) else None
            if fn is None or e.keywords:
                self.fail(e, f"the call {ast.unparse(e.func)}(...)")
            args = [self.expr(a) for a in e.args]
            if all(not isinstance(a, tuple) for a in args):
                return fn(*args)
            if fn in (min, max):
                ty = types.float64 if any(self.type_of(a) == types.float64 for a in args) \
                    else types.intp
            else:
                ty = types.float64
            values = [self.cast(a, ty) for a in args]
            if fn in (min, max):        # numba's min and max (Python's order, NaN kept)
                return ty, do_minmax(self.ctx, self.b, [ty] * len(values), values,
                                     operator.gt if fn is max else operator.lt)
            return ty, self.impl(fn, signature(ty, *([ty] * len(values))))(self.b, values)
        if isinstance(e, ast.Compare):
            return types.boolean, self.truth(e)
        self.fail(e, f"an expression of kind {type(e).__name__}")

    def binary(self, op, left, right):
        if not isinstance(left, tuple) and not isinstance(right, tuple):
            return op(left, right)          # as Python folds constants
        lt, rt = self.type_of(left), self.type_of(right)
        if op is operator.truediv or types.float64 in (lt, rt):
            ty = types.float64
            res = types.float64
        else:
            ty = res = types.intp
        return res, self.impl(op, signature(res, ty, ty))(
            self.b, (self.cast(left, ty), self.cast(right, ty)))

    def truth(self, test):
        if not (isinstance(test, ast.Compare) and len(test.ops) == 1):
            self.fail(test, "a condition other than one comparison")
        op = _COMPARE.get(type(test.ops[0]))
        if op is None:
            self.fail(test, f"the comparison {type(test.ops[0]).__name__}")
        left, right = self.expr(test.left), self.expr(test.comparators[0])
        ty = types.float64 if types.float64 in (self.type_of(left), self.type_of(right)) \
            else types.intp
        return self.impl(op, signature(types.boolean, ty, ty))(
            self.b, (self.cast(left, ty), self.cast(right, ty)))

    def integer(self, e):
        value = self.expr(e)
        if self.type_of(value) != types.intp:
            self.fail(e, "a count or index that is not a whole number")
        return self.as_value(value)

    def index(self, s):
        parts = s.elts if isinstance(s, ast.Tuple) else [s]
        values = [self.integer(p) for p in parts]
        if len(values) == 1:
            return types.intp, values[0]
        ty = types.UniTuple(types.intp, len(values))
        return ty, self.ctx.make_tuple(self.b, ty, values)

    def array(self, e):
        if not (isinstance(e, ast.Name) and e.id in self.arrays):
            self.fail(e, "an item of something other than an argument array")
        aty, ary = self.arrays[e.id]
        if not isinstance(aty, types.Array):
            self.fail(e, f"the argument {e.id!r} is a {aty}, not an array")
        return aty, ary

    # -- values -----------------------------------------------------------
    @staticmethod
    def type_of(value):
        if isinstance(value, tuple):
            return value[0]
        return types.float64 if isinstance(value, float) else types.intp

    def as_value(self, value):
        if isinstance(value, tuple):
            return value[1]
        return self.ctx.get_constant(self.type_of(value), value)

    def cast(self, value, ty):
        from_ty = self.type_of(value)
        if not isinstance(value, tuple):
            return self.ctx.get_constant(ty, float(value) if ty == types.float64 else value)
        return self.ctx.cast(self.b, value[1], from_ty, ty) if from_ty != ty else value[1]
