"""Laws and plant maths compiled from their one Python definition (no second copy anywhere).

A control law (``Controller.law(self, t, z0, z1, z2, memory, dt, ops)``) or a piece of plant
maths (``f(ops, ...)``) is read from its own source (``inspect.getsource``), parsed with
:mod:`ast` and rewritten for numba:

- the ``ops`` parameter is dropped and ``ops.NAME`` becomes ``nbops.NAME``
  (:mod:`ftctrl.compiled.ops`, SCALAR's primitives, the same bits);
- an object argument that is constant for a run (``self``, its frozen ``gains``, a
  :class:`~ftctrl.plants.inverse_map.DiffDrive`) is folded: ``g = self.gains`` is dropped and
  ``g.X`` / ``self.gains.X`` / ``drive.X`` become the value as a constant; module constants too;
- constant expressions are evaluated by Python itself (so ``abs(A0) ** (1 - beta1)`` has the bits
  the Python path computes at run time), a local assigned once from a constant is substituted,
  and ``if``/``x if c else y`` with a constant condition keep only the branch taken (the code of
  an option that is off is gone);
- module-level functions the code calls are translated the same way, recursively, each once per
  set of folded arguments; ``x ** p`` becomes ``nbops.pow`` (Python's float power, which raises
  where numba would return inf), ``float("nan")`` ``nbops.NAN``, ``X is True`` ``X`` (floats:
  a bool).

Anything else (another attribute of ``self``, a method call, a global that is neither a number
nor a function) raises :class:`Untranslatable`; the caller then runs the Python path.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import math
import operator
import textwrap
import types

_NUMBER = (bool, int, float, str)
_KEEP_BUILTINS = {"abs", "float", "bool", "len", "range"}  # (not int: int(nan) raises in Python, not in numba)
_MATH_SAFE = {"isfinite", "isnan", "isinf", "fabs"}  # math functions that never raise (the rest: nbops's, or not at all)


class Untranslatable(Exception):
    """The code uses something the compiled path does not cover."""


class _Static:
    """An object folded into the code (its attributes become constants)."""

    def __init__(self, obj):
        self.obj = obj


def _const(value) -> ast.expr:
    if isinstance(value, float) and not math.isfinite(value):
        if value != value:
            return ast.Attribute(ast.Name("nbops", ast.Load()), "NAN", ast.Load())
        inf = ast.Attribute(ast.Name("nbops", ast.Load()), "INF", ast.Load())
        return inf if value > 0 else ast.UnaryOp(ast.USub(), inf)
    return ast.Constant(value)


def _value(node):
    """The Python value of a constant node (nbops.NAN / INF included), or raise KeyError."""
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "nbops":
        if node.attr in ("NAN", "INF"):
            return getattr(math, node.attr.lower())
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        v = _value(node.operand)
        if isinstance(v, float):
            return -v
    raise KeyError


def _is_const(node) -> bool:
    try:
        _value(node)
    except KeyError:
        return False
    return True


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow, ast.BitAnd: operator.and_,
        ast.BitOr: operator.or_, ast.BitXor: operator.xor, ast.USub: operator.neg, ast.UAdd: operator.pos,
        ast.Not: operator.not_, ast.Invert: operator.invert, ast.Eq: operator.eq, ast.NotEq: operator.ne,
        ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge, ast.Is: operator.is_,
        ast.IsNot: operator.is_not}


def _fold(node: ast.expr) -> ast.expr:
    """``node`` evaluated by Python where every operand is a constant (else unchanged): the same
    operations on the same values as the Python path's at run time."""
    try:
        if isinstance(node, ast.BinOp):
            return _const(_OPS[type(node.op)](_value(node.left), _value(node.right)))
        if isinstance(node, ast.UnaryOp):
            return _const(_OPS[type(node.op)](_value(node.operand)))
        if isinstance(node, ast.Compare):
            vals = [_value(node.left), *(_value(c) for c in node.comparators)]
            return _const(all(_OPS[type(op)](a, b) for op, a, b in zip(node.ops, vals, vals[1:])))
        if isinstance(node, ast.BoolOp):
            vals = [_value(v) for v in node.values]
            out = vals[0]
            for v in vals[1:]:
                if (not out) if isinstance(node.op, ast.Or) else out:
                    out = v
            return _const(out)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "abs" and len(node.args) == 1:
            return _const(abs(_value(node.args[0])))
        if isinstance(node, ast.IfExp) and _is_const(node.test):
            return node.body if _value(node.test) else node.orelse
    except (KeyError, ArithmeticError, ValueError, TypeError):
        pass
    return node


def _locals(fn_node: ast.FunctionDef) -> dict[str, int]:
    """Every name the function binds, with how many times it is bound (parameters once)."""
    out: dict[str, int] = {a.arg: 1 for a in fn_node.args.args}
    for n in ast.walk(fn_node):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
            out[n.id] = out.get(n.id, 0) + 1
    return out


class _Rewrite(ast.NodeTransformer):
    """One pass over one function body: folding, substitution, ops and helper calls."""

    def __init__(self, tr: Translator, fn, env: dict, local: dict[str, int], dropped: set[str]):
        self.tr, self.fn, self.env, self.local, self.dropped = tr, fn, env, local, dropped

    # --- what a name or an attribute stands for ---------------------------------------------
    def static(self, node):
        """The folded object or constant ``node`` stands for, or ``None`` (a run-time value)."""
        if isinstance(node, ast.Name):
            if node.id in self.env:
                return self.env[node.id]
            if node.id == "nbops":  # already rewritten
                return None
            if node.id in self.local or node.id in self.dropped:
                return None
            g = self.fn.__globals__
            if node.id in g:
                v = g[node.id]
            elif node.id in _KEEP_BUILTINS:
                return None
            elif hasattr(builtins, node.id):
                raise Untranslatable(f"builtin {node.id} in {self.fn.__qualname__}")
            else:
                raise Untranslatable(f"unknown name {node.id} in {self.fn.__qualname__}")
            if isinstance(v, _NUMBER):
                return v
            return _Static(v) if isinstance(v, types.ModuleType) else v
        if isinstance(node, ast.Attribute):
            base = self.static(node.value)
            if isinstance(base, _Static):
                if not hasattr(base.obj, node.attr):
                    raise Untranslatable(f"{node.attr} in {self.fn.__qualname__}")
                v = getattr(base.obj, node.attr)
                return v if isinstance(v, _NUMBER) else _Static(v)
        return None

    def visit_Name(self, node):
        if isinstance(node.ctx, ast.Load):
            v = self.static(node)
            if isinstance(v, _NUMBER):
                return _const(v)
            if v is not None and not isinstance(v, types.FunctionType):
                raise Untranslatable(f"{node.id} ({type(v).__name__}) in {self.fn.__qualname__}")
        return node

    def visit_Attribute(self, node):
        if not isinstance(node.ctx, ast.Load):
            raise Untranslatable(f"assignment to {ast.unparse(node)} in {self.fn.__qualname__}")
        if isinstance(node.value, ast.Name) and node.value.id in self.dropped:  # ops.NAME
            if node.attr not in self.tr.ops_names:
                raise Untranslatable(f"ops.{node.attr} (not compiled) in {self.fn.__qualname__}")
            return ast.Attribute(ast.Name("nbops", ast.Load()), node.attr, ast.Load())
        v = self.static(node)
        if isinstance(v, _NUMBER):
            return _const(v)
        if isinstance(v, _Static) and callable(v.obj) and self.static(node.value) is not None \
                and getattr(self.static(node.value), "obj", None) is math:  # math.NAME(...): nbops's where it has it
            if node.attr not in self.tr.ops_names and node.attr not in _MATH_SAFE:
                raise Untranslatable(f"math.{node.attr} in {self.fn.__qualname__}")
            mod = "nbops" if node.attr in self.tr.ops_names else "math"
            return ast.Attribute(ast.Name(mod, ast.Load()), node.attr, ast.Load())
        if v is not None:
            raise Untranslatable(f"{ast.unparse(node)} in {self.fn.__qualname__}")
        raise Untranslatable(f"attribute {ast.unparse(node)} in {self.fn.__qualname__}")

    # --- statements ------------------------------------------------------------------------
    def visit_Assign(self, node):
        if len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            v = self.static(node.value)
            if isinstance(v, _Static):  # g = self.gains: an alias of a folded object
                self.env[node.targets[0].id] = v
                return None
        self.generic_visit(node)
        t = node.targets[0]
        if len(node.targets) == 1 and isinstance(t, ast.Name) and self.local.get(t.id) == 1 and _is_const(node.value):
            self.env[t.id] = _value(node.value)  # assigned once, a constant: substituted
            return None
        if (len(node.targets) == 1 and isinstance(t, ast.Tuple) and isinstance(node.value, ast.Tuple)
                and all(isinstance(e, ast.Name) and self.local.get(e.id) == 1 for e in t.elts)
                and all(_is_const(e) for e in node.value.elts)):
            for e, v in zip(t.elts, node.value.elts):
                self.env[e.id] = _value(v)
            return None
        return node

    def visit_If(self, node):
        node.test = self.visit(node.test)
        if _is_const(node.test):
            body = node.body if _value(node.test) else node.orelse
            out = []
            for s in body:
                r = self.visit(s)
                out.extend(r if isinstance(r, list) else ([r] if r is not None else []))
            return out or None
        for field in ("body", "orelse"):
            out = []
            for s in getattr(node, field):
                r = self.visit(s)
                out.extend(r if isinstance(r, list) else ([r] if r is not None else []))
            setattr(node, field, out)
        if not node.body:
            node.body = [ast.Pass()]
        return node

    def visit_Expr(self, node):
        if isinstance(node.value, ast.Constant):  # a docstring
            return None
        self.generic_visit(node)
        return node

    # --- expressions -------------------------------------------------------------------------
    def visit_BinOp(self, node):
        self.generic_visit(node)
        out = _fold(node)
        if out is node and isinstance(node.op, ast.Pow):  # Python's float power (raises where numba gives inf)
            return ast.Call(ast.Attribute(ast.Name("nbops", ast.Load()), "pow", ast.Load()), [node.left, node.right], [])
        return out

    def visit_UnaryOp(self, node):
        self.generic_visit(node)
        return _fold(node)

    def visit_BoolOp(self, node):
        self.generic_visit(node)
        return _fold(node)

    def visit_IfExp(self, node):
        node.test = self.visit(node.test)
        if _is_const(node.test):
            return self.visit(node.body if _value(node.test) else node.orelse)
        node.body, node.orelse = self.visit(node.body), self.visit(node.orelse)
        return node

    def visit_Compare(self, node):
        self.generic_visit(node)
        if len(node.ops) == 1 and isinstance(node.ops[0], ast.Is) and isinstance(node.comparators[0], ast.Constant) \
                and node.comparators[0].value is True and not _is_const(node.left):
            return node.left  # ``sat is True``: a bool on floats
        return _fold(node)

    def visit_Call(self, node):
        f = node.func
        if isinstance(f, ast.Name) and f.id == "float" and len(node.args) == 1 and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            return _const(float(node.args[0].value))
        if isinstance(f, ast.Attribute) and not (isinstance(f.value, ast.Name) and f.value.id in self.dropped):
            v = self.static(f)
            if isinstance(v, _Static) and isinstance(v.obj, types.MethodType) and isinstance(v.obj.__func__, types.FunctionType):
                # a method of a folded object (e.g. a sub-controller's law): its function, ``self`` folded
                return self.tr.call(v.obj.__func__, node, self, bound=v.obj.__self__)
        if isinstance(f, ast.Attribute):
            node.args = [self.visit(a) for a in node.args]
            node.func = self.visit(f)
            return _fold(node)
        v = self.static(f) if isinstance(f, ast.Name) else None
        if isinstance(v, types.FunctionType):
            return self.tr.call(v, node, self)
        self.generic_visit(node)
        return _fold(node)


class Translator:
    """Collects the translated functions of one compiled module; :meth:`source` is their code."""

    def __init__(self, ops_names, decorator: str = "njit(cache=True)"):
        self.ops_names = frozenset(ops_names)
        self.decorator = decorator
        self.defs: list[str] = []
        self._done: dict[tuple, str] = {}
        self._keep: list = []

    def function(self, fn, static: dict | None = None, dropped=("ops",)) -> str:
        """Translate ``fn`` with the parameters in ``static`` (name -> object or number) folded
        and those in ``dropped`` removed; returns the generated function's name."""
        static = dict(static or {})
        key = (fn, tuple(sorted((k, v if isinstance(v, _NUMBER) else id(v)) for k, v in static.items())), tuple(dropped))
        self._keep.append(static)  # (the ids in the key stay those objects')
        if key in self._done:
            return self._done[key]
        name = f"{fn.__name__.strip('_')}_{len(self._done)}"
        self._done[key] = name
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
        except (OSError, TypeError, SyntaxError) as err:
            raise Untranslatable(f"no source for {fn!r}: {err}") from err
        node = tree.body[0]
        if not isinstance(node, ast.FunctionDef) or node.args.vararg or node.args.kwarg or node.args.kwonlyargs:
            raise Untranslatable(f"{fn.__qualname__}: not a plain function")
        for n in ast.walk(node):
            if isinstance(n, (ast.Lambda, ast.FunctionDef, ast.ClassDef, ast.Global, ast.Nonlocal, ast.Yield,
                              ast.With, ast.Try)) and n is not node:
                raise Untranslatable(f"{fn.__qualname__}: {type(n).__name__}")
        env = {k: (v if isinstance(v, _NUMBER) else _Static(v)) for k, v in static.items()}
        local = _locals(node)
        rw = _Rewrite(self, fn, env, local, set(dropped))
        body = []
        for stmt in node.body:
            r = rw.visit(stmt)
            body.extend(r if isinstance(r, list) else ([r] if r is not None else []))
        node.body = body or [ast.Pass()]
        node.decorator_list = []
        node.args.defaults = []
        node.args.args = [a for a in node.args.args if a.arg not in static and a.arg not in dropped]
        node.name = name
        node.returns = None
        for a in node.args.args:
            a.annotation = None
        self.defs.append(f"@{self.decorator}\n{ast.unparse(ast.fix_missing_locations(node))}\n")
        return name

    def call(self, fn, node: ast.Call, rw: _Rewrite, bound=None) -> ast.Call:
        """A call of the module function ``fn`` from translated code: its object and ``ops``
        arguments folded or dropped, the rest translated. ``bound``: the object of a method call
        (``fn``'s first parameter, folded)."""
        if any(isinstance(a, ast.Starred) for a in node.args) or any(k.arg is None for k in node.keywords):
            raise Untranslatable(f"starred call of {fn.__qualname__}")
        params = list(inspect.signature(fn).parameters.values())
        static, dropped, args = {}, [], []
        if bound is not None:
            static[params[0].name] = bound
            params = params[1:]
        try:
            given = inspect.Signature(params).bind(*node.args, **{k.arg: k.value for k in node.keywords}).arguments
        except TypeError as err:
            raise Untranslatable(f"call of {fn.__qualname__}: {err}") from err
        for p in params:
            if p.name not in given:
                if isinstance(p.default, _NUMBER):
                    static[p.name] = p.default
                    continue
                raise Untranslatable(f"default {p.name} of {fn.__qualname__}")
            a = given[p.name]
            if isinstance(a, ast.Name) and a.id in rw.dropped:
                dropped.append(p.name)
                continue
            v = rw.static(a)
            if isinstance(v, (_Static, *_NUMBER)) and not (isinstance(v, _Static) and v.obj is math):
                static[p.name] = v.obj if isinstance(v, _Static) else v
                continue
            args.append(rw.visit(a))
        name = self.function(fn, static, dropped)
        return ast.Call(ast.Name(name, ast.Load()), args, [])

    def source(self) -> str:
        return "\n\n".join(self.defs)
