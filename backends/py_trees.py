"""The py_trees backend: a mission as a small importable Python package running on py_trees 2.x.

`emit(mission, options)` returns the files of package `<mission>/`:

- `behaviours.py`: one behaviour class per check and action definition. Checks evaluate
  their condition on the blackboard; actions run the model's update statements as Python
  (exact integer semantics, range checks) and return the model's status; where the model
  leaves a choice open, the action asks a hook (a `decide_<label>` method, by default the
  registered callables) and checks the answer against the allowed set.
- `tree.py`: the tree built from py_trees composites and decorators (memory flags and
  parallel policies always stated) and the `Mission` class (blackboard, environment
  inputs, hooks, per-tick trace records).
- `runtime.py`: support code shipped verbatim (`codegen/runtime/py_trees_runtime.py`).
- `__init__.py`, `__main__.py`: the package's API and the trace replayer
  (`python -m <mission> --inputs trace.jsonl`).

The generated code depends only on py_trees and the standard library. Python identifiers
are mangled (`bt_dsl.codegen.Namer`); blackboard keys, node names and paths keep the names
of the `.bt` file, since they are strings. This module builds a view model (lines of code,
tables); the templates under `codegen/templates/py_trees/` only interpolate it.
"""

from __future__ import annotations

import builtins
import json
import re
import sys
import textwrap
from dataclasses import dataclass, field
from importlib import resources

from bt_dsl.backends import EmitOptions
from bt_dsl.codegen import PYTHON_RESERVED, Namer, ascii_identifier, header_lines, render
from bt_dsl.model import (
    ActionDef,
    AnyValue,
    Assign,
    BinOp,
    Binary,
    BoolLit,
    BoolType,
    Call,
    CheckDef,
    Composite,
    CompositeKind,
    ConstRef,
    Decorator,
    DecoratorKind,
    EnumLit,
    EnumType,
    Exactly,
    Expr,
    Func,
    If,
    InRange,
    InSet,
    IntLit,
    IntType,
    Ite,
    Leaf,
    Mission,
    Node,
    OneOf,
    OneShotPolicy,
    Parallel,
    ParallelPolicy,
    ParamRef,
    Return,
    Scope,
    Status,
    UnOp,
    Unary,
    VarDecl,
    VarRef,
)
from bt_dsl.model.docs import doc_text
from bt_dsl.model.evaluate import ConstFrame, evaluate
from bt_dsl.model.expr import walk
from bt_dsl.model.printer import choice as bt_choice
from bt_dsl.model.printer import expr as bt_expr
from bt_dsl.model.printer import type_text
from bt_dsl.model.stmt import choices_of, walk_stmts

TARGET = "py_trees"

#: What the backend can express: every construct of the language. (Specs are not code: the
#: checkers verify them; the generated package runs the verified tree.)
CAPABILITIES = frozenset({
    "sequence", "selector", "memory", "parallel.success_on_all", "parallel.success_on_one",
    "parallel.success_on_selected", "parallel.synchronise", *(k.value for k in DecoratorKind),
    "check", "action", "params", "locals", "on_halt", "nondeterministic.value",
    "nondeterministic.status", "nondeterministic.initial", "environment", "assume",
})

LINE_LENGTH = 99
INDENT = "    "

#: attributes of py_trees behaviours and of the runtime's leaf classes: a parameter, local or
#: hook method of a generated class must not take one of these names
BEHAVIOUR_ATTRIBUTES = frozenset({
    "id", "name", "blackboards", "qualified_name", "status", "iterator", "parent", "children",
    "logger", "feedback_message", "blackbox_level", "setup", "initialise", "terminate",
    "update", "shutdown", "attach_blackboard_client", "setup_with_descendants", "tick_once",
    "tick", "iterate", "visit", "stop", "has_parent_with_name", "has_parent_with_instance_type",
    "tip", "bt_path", "bt_context", "blackboard", "bounded", "div", "mod", "choose", "ask",
    "on_halt", "DEFINITION", "READS", "WRITES", "LOCALS",
})

#: names the generated modules import or define besides the mission's own
GENERATED_NAMES = frozenset({
    "runtime", "leaves", "Action", "Check", "Context", "Status", "read_key", "write_key",
    "create_root", "violated_assumptions", "context", "behaviours", "env", "broken", "Mission",
    "NODE_PATHS", "BLACKBOARD", "ENVIRONMENT", "LOCALS", "allowed", "main", "annotations",
})

RESERVED = PYTHON_RESERVED | frozenset(dir(builtins)) | GENERATED_NAMES


class PyNamer(Namer):
    """`Namer` for Python identifiers. A name that starts with two underscores also gets an
    `x` in front (`__init__` -> `x__init__`): Python gives `__x__` names special meanings and
    rewrites `__x` attributes inside class bodies."""

    def __call__(self, key: object, name: str) -> str:
        return super().__call__(key, "x" + name if name.startswith("__") else name)


def package_name(mission: Mission, source: str) -> str:
    """The package's (and module's) name: the mission's name, made a safe module name."""
    base = mission.name or source.rsplit("/", 1)[-1].removesuffix(".bt") or "mission"
    name = ascii_identifier(base)
    if name in RESERVED or name in sys.stdlib_module_names or name in ("bt_dsl", "py_trees") \
            or name.startswith("__"):
        name += "_mission"
    return name


# ---- literals and expressions ---------------------------------------------------------------


def py_str(s: str) -> str:
    """A double-quoted Python string literal (JSON's escapes are Python's)."""
    return json.dumps(s, ensure_ascii=False)


def literal(v) -> str:
    if isinstance(v, Status):
        return f"Status.{v.name}"
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return py_str(v)
    if isinstance(v, range):
        return f"range({v.start}, {v.stop})"
    if isinstance(v, tuple):
        inner = ", ".join(literal(x) for x in v)
        return f"({inner},)" if len(v) == 1 else f"({inner})"
    raise TypeError(f"no Python literal for {v!r}")


def docstring(text: str, indent: str) -> list[str]:
    """`text` as a docstring at `indent` (triple quotes and backslashes escaped)."""
    text = text.replace("\\", "\\\\").replace('"""', '\\"\\"\\"').strip()
    if text.endswith('"'):
        text = text[:-1] + '\\"'
    lines = text.split("\n")
    if len(lines) == 1:
        return [f'{indent}"""{lines[0]}"""']
    return [f'{indent}"""{lines[0]}', *[(indent + ln).rstrip() for ln in lines[1:]], f'{indent}"""']


@dataclass
class PCall:
    """A call to print, fitted to the line length like black does (one line, or one
    argument per line with a trailing comma)."""

    func: str
    args: list[tuple[str, object]]  # (keyword or "", value: str | PCall | PList)


@dataclass
class PList:
    items: list[object]


def flat(x) -> str:
    if isinstance(x, str):
        return x
    if isinstance(x, PList):
        return "[" + ", ".join(flat(i) for i in x.items) + "]"
    return x.func + "(" + ", ".join((f"{k}={flat(v)}" if k else flat(v)) for k, v in x.args) + ")"


def fit(x, depth: int, prefix: str = "", suffix: str = "") -> list[str]:
    pad = INDENT * depth
    one = pad + prefix + flat(x) + suffix
    if len(one) <= LINE_LENGTH or isinstance(x, str):
        return [one]
    if isinstance(x, PList):
        inner = ", ".join(flat(i) for i in x.items)
        if len(pad + INDENT + inner) <= LINE_LENGTH and len(x.items) == 1:
            return [pad + prefix + "[", pad + INDENT + inner, pad + "]" + suffix]
        out = [pad + prefix + "["]
        for item in x.items:
            out += fit(item, depth + 1, "", ",")
        return out + [pad + "]" + suffix]
    inner = ", ".join((f"{k}={flat(v)}" if k else flat(v)) for k, v in x.args)
    if len(pad + INDENT + inner) <= LINE_LENGTH:
        return [pad + prefix + x.func + "(", pad + INDENT + inner, pad + ")" + suffix]
    out = [pad + prefix + x.func + "("]
    for k, v in x.args:
        out += fit(v, depth + 1, f"{k}=" if k else "", ",")
    return out + [pad + ")" + suffix]


# Python precedence levels, loosest first
TERNARY, OR, AND, NOT, CMP, SUM, PROD, NEG, ATOM = 1, 2, 3, 4, 5, 10, 11, 12, 15

_CMP = {BinOp.EQ: "==", BinOp.NE: "!=", BinOp.LT: "<", BinOp.LE: "<=", BinOp.GT: ">",
        BinOp.GE: ">=", BinOp.IFF: "=="}


class PyExpr:
    """Prints resolved expressions as Python with the model's meaning: `div`/`mod` through
    the runtime's truncating helpers, `->` as `not a or b`, comparisons never chained."""

    def __init__(self, var, param, const, arith: str):
        self.var = var  # VarRef -> Python expression
        self.param = param  # parameter name -> Python expression
        self.const = const  # constant name -> Python name
        self.arith = arith  # prefix of the div/mod helpers: "self." in leaves, "runtime." else

    def __call__(self, e: Expr, need: int = TERNARY) -> str:
        text, lv = self._expr(e)
        return f"({text})" if lv < need else text

    def _expr(self, e: Expr) -> tuple[str, int]:
        if isinstance(e, BoolLit):
            return ("True" if e.value else "False"), ATOM
        if isinstance(e, IntLit):
            return str(e.value), (NEG if e.value < 0 else ATOM)
        if isinstance(e, ConstRef):
            return self.const(e.name), ATOM
        if isinstance(e, EnumLit):
            return py_str(e.member), ATOM
        if isinstance(e, VarRef):
            return self.var(e), ATOM
        if isinstance(e, ParamRef):
            return self.param(e.name), ATOM
        if isinstance(e, Unary):
            if e.op is UnOp.NOT:
                return f"not {self(e.arg, NOT)}", NOT
            return f"-{self(e.arg, NEG + 1)}", NEG
        if isinstance(e, Binary):
            op = e.op
            if op is BinOp.AND:
                return f"{self(e.left, AND)} and {self(e.right, AND + 1)}", AND
            if op is BinOp.OR:
                return f"{self(e.left, OR)} or {self(e.right, OR + 1)}", OR
            if op is BinOp.IMPLIES:
                return f"not {self(e.left, NOT)} or {self(e.right, AND)}", OR
            if op in _CMP:
                return f"{self(e.left, CMP + 1)} {_CMP[op]} {self(e.right, CMP + 1)}", CMP
            if op in (BinOp.ADD, BinOp.SUB):
                sym = "+" if op is BinOp.ADD else "-"
                return f"{self(e.left, SUM)} {sym} {self(e.right, SUM + 1)}", SUM
            if op is BinOp.MUL:
                return f"{self(e.left, PROD)} * {self(e.right, PROD + 1)}", PROD
            fn = "div" if op is BinOp.DIV else "mod"
            return f"{self.arith}{fn}({self(e.left)}, {self(e.right)})", ATOM
        if isinstance(e, Ite):
            return f"{self(e.then, OR)} if {self(e.cond, OR)} else {self(e.other, TERNARY)}", TERNARY
        if isinstance(e, InSet):
            items = [self(i) for i in e.items]
            tup = f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})"
            return f"{self(e.elem, CMP + 1)} in {tup}", CMP
        if isinstance(e, Call):
            args = [self(a) for a in e.args]
            if e.func is Func.COUNT:
                tup = f"({args[0]},)" if len(args) == 1 else f"({', '.join(args)})"
                return f"{tup}.count(True)", ATOM
            return f"{e.func.value}({', '.join(args)})", ATOM
        raise TypeError(f"{type(e).__name__} has no Python form in a leaf")


def int_within(t, lo: int, hi: int) -> bool:
    return isinstance(t, IntType) and lo <= t.lo and t.hi <= hi


def domain_of(t) -> tuple | range:
    if isinstance(t, BoolType):
        return (False, True)
    if isinstance(t, IntType):
        return range(t.lo, t.hi + 1)
    if isinstance(t, EnumType):
        return tuple(t.members)
    raise TypeError(f"no domain for {t}")


def initial_of(v: VarDecl) -> tuple[object, tuple | range | None]:
    """(fixed initial value, None) or (None, the values the model allows initially)."""
    init = v.init
    frame = ConstFrame()
    if isinstance(init, Exactly):
        return evaluate(init.expr, frame), None
    if isinstance(init, OneOf):
        return None, tuple(dict.fromkeys(evaluate(i, frame) for i in init.items))
    if isinstance(init, InRange):
        return None, range(evaluate(init.lo, frame), evaluate(init.hi, frame) + 1)  # type: ignore[operator]
    return None, domain_of(v.type)


# ---- leaf classes -----------------------------------------------------------------------------


@dataclass
class LeafClass:
    name: str  # Python class name
    definition: str
    base: str  # "Check" | "Action"
    doc: list[str]
    reads: tuple[str, ...]
    writes: tuple[str, ...]
    locals_table: list[tuple[str, str]] = field(default_factory=list)
    init: list[str] = field(default_factory=list)  # the __init__ method, or empty
    methods: list[list[str]] = field(default_factory=list)


class Module:
    """The module-level names of `behaviours.py`: constants, enum domains, classes."""

    def __init__(self, m: Mission):
        self.m = m
        self.names = PyNamer(RESERVED)
        self.consts = [(self.names(("const", c.name), c.name), literal(c.value)) for c in m.consts]
        self.enums = [(self.names(("enum", e.name), e.name.upper()), literal(tuple(e.members)))
                      for e in m.enums]
        self.classes = {d.name: self.names(("def", d.name), d.name) for d in (*m.checks, *m.actions)}
        #: per definition, the namer of its instance attributes (parameters come first)
        self.attributes: dict[str, PyNamer] = {}
        for d in (*m.checks, *m.actions):
            namer = PyNamer(RESERVED | BEHAVIOUR_ATTRIBUTES)
            for prm in d.params:
                namer(("param", prm.name), prm.name)
            self.attributes[d.name] = namer

    def const(self, name: str) -> str:
        return self.names.names[("const", name)]

    def domain_text(self, t, prefix: str = "") -> str:
        """The values of type `t` as Python (`prefix` qualifies the enum constants of
        `behaviours.py` from another module)."""
        if isinstance(t, EnumType):
            return prefix + self.names.names[("enum", t.name)]
        return literal(domain_of(t))


def _read_order(exprs) -> list[VarRef]:
    """Blackboard and environment variables read by `exprs`, in order of first appearance."""
    seen: dict[str, VarRef] = {}
    for e in exprs:
        for x in walk(e):
            if isinstance(x, VarRef) and x.scope is not Scope.LOCAL and x.name not in seen:
                seen[x.name] = x
    return list(seen.values())


def _reads_before_assignment(stmts) -> list[VarRef]:
    """The blackboard and environment variables that some path through `stmts` reads before
    it assigns them, in order of first appearance."""
    found: dict[str, VarRef] = {}

    def reads(e: Expr, assigned: frozenset) -> None:
        for x in walk(e):
            if isinstance(x, VarRef) and x.scope is not Scope.LOCAL and x.name not in assigned:
                found.setdefault(x.name, x)

    def run(body, assigned: frozenset) -> frozenset | None:
        """The variables surely assigned after `body`, or None if every path returns."""
        for st in body:
            if isinstance(st, Return):
                return None
            if isinstance(st, Assign):
                c = st.value
                for e in ([c.expr] if isinstance(c, Exactly) else c.items if isinstance(c, OneOf)
                          else [c.lo, c.hi] if isinstance(c, InRange) else []):
                    reads(e, assigned)
                if st.scope is not Scope.LOCAL:
                    assigned = assigned | {st.target}
            elif isinstance(st, If):
                outs = []
                for cond, sub in st.branches:
                    reads(cond, assigned)
                    outs.append(run(sub, assigned))
                outs.append(run(st.orelse, assigned))
                live = [o for o in outs if o is not None]
                if not live:
                    return None
                assigned = frozenset.intersection(*live)
        return assigned

    run(stmts, frozenset())
    return list(found.values())


def _stmt_exprs(stmts) -> list[Expr]:
    out: list[Expr] = []
    for s in walk_stmts(stmts):
        if isinstance(s, Assign):
            c = s.value
            if isinstance(c, Exactly):
                out.append(c.expr)
            elif isinstance(c, OneOf):
                out.extend(c.items)
            elif isinstance(c, InRange):
                out.extend((c.lo, c.hi))
        elif isinstance(s, If):
            out.extend(cond for cond, _ in s.branches)
    return out


class Body:
    """One method's statements as Python lines (blackboard through the leaf's client)."""

    def __init__(self, module: Module, attrs: dict[str, str], decide: dict[str, str],
                 locals_: dict[str, VarDecl], variables: dict[str, VarDecl]):
        self.module = module
        self.attrs = attrs  # param / local name -> attribute
        self.decide = decide  # label -> hook method
        self.locals = locals_
        self.variables = variables
        self.names = PyNamer(RESERVED | {"self"})
        self.read: set[str] = set()
        self.expr = PyExpr(self.var, lambda n: f"self.{attrs[n]}", module.const, "self.")

    def var(self, v: VarRef) -> str:
        if v.scope is Scope.LOCAL:
            return f"self.{self.attrs[v.name]}"
        return self.names(v.name, v.name)

    def prologue(self, stmts) -> list[str]:
        """Reads of the variables the statements use, at the top: only those that some path
        reads before assigning them (the others live in Python locals from their assignment)."""
        self.read = {v.name for v in _read_order(_stmt_exprs(stmts))}
        return [f"{self.var(v)} = read_key(self.blackboard, {py_str(v.name)})"
                for v in _reads_before_assignment(stmts)]

    def stmts(self, stmts, depth: int) -> list[str]:
        """`stmts` as lines indented `depth` levels (long calls split as black would)."""
        pad = INDENT * depth
        out: list[str] = []
        for s in stmts:
            if isinstance(s, Assign):
                for prefix, value in self.assign(s):
                    out += fit(value, depth, prefix)
            elif isinstance(s, Return):
                if len(s.statuses) == 1:
                    out.append(f"{pad}return Status.{s.statuses[0].name}")
                else:
                    out += fit(self.choose(s.label, literal(tuple(s.statuses))), depth, "return ")
            elif isinstance(s, If):
                for i, (cond, body) in enumerate(s.branches):
                    out.append(f"{pad}{'if' if i == 0 else 'elif'} {self.expr(cond, OR)}:")
                    out.extend(self.stmts(body, depth + 1) or [pad + INDENT + "pass"])
                if s.orelse:
                    out.append(f"{pad}else:")
                    out.extend(self.stmts(s.orelse, depth + 1))
        return out

    def choose(self, label: str, allowed: str) -> PCall:
        return PCall("self.choose", [("", py_str(label)), ("", allowed), ("", f"self.{self.decide[label]}")])

    def assign(self, s: Assign) -> list[tuple[str, object]]:
        """(prefix, value) pairs: the statement's lines before fitting."""
        decl = self.locals.get(s.target) if s.scope is Scope.LOCAL else self.variables[s.target]
        t = decl.type
        c = s.value
        checked = isinstance(t, IntType)
        value: object
        if isinstance(c, Exactly):
            value = self.expr(c.expr)
            checked = checked and not int_within(c.expr.type, t.lo, t.hi)
        elif isinstance(c, OneOf):
            items = [self.expr(i) for i in c.items]
            value = self.choose(c.label, f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})")
            checked = checked and not all(int_within(i.type, t.lo, t.hi) for i in c.items)
        elif isinstance(c, InRange):
            hi = (str(c.hi.value + 1) if isinstance(c.hi, IntLit)
                  else f"{self.expr(c.hi, SUM)} + 1")
            value = self.choose(c.label, f"range({self.expr(c.lo)}, {hi})")
            checked = checked and not (int_within(c.lo.type, t.lo, t.hi) and int_within(c.hi.type, t.lo, t.hi))
        else:
            assert isinstance(c, AnyValue)
            value = self.choose(c.label, self.module.domain_text(t))
            checked = False
        if checked:
            value = PCall("self.bounded", [("", py_str(s.target)), ("", value), ("", str(t.lo)), ("", str(t.hi))])
        key = py_str(s.target)
        if s.scope is Scope.LOCAL:
            return [(f"self.{self.attrs[s.target]} = ", value)]
        if s.target not in self.read:
            return [("", PCall("write_key", [("", "self.blackboard"), ("", key), ("", value)]))]
        name = self.names(s.target, s.target)
        return [(f"{name} = ", value), ("", f"write_key(self.blackboard, {key}, {name})")]


def _annotation(t) -> str:
    if isinstance(t, BoolType):
        return "bool"
    if isinstance(t, IntType):
        return "int"
    return "str"


def _params_text(params) -> str:
    return "(" + ", ".join(f"{p.name}: {type_text(p.type_expr)}" for p in params) + ")" if params else ""


def _class_doc(doc: str, signature: str) -> str:
    """The definition's comment, then its `.bt` signature (what the class implements)."""
    text = doc_text(doc)
    sig = textwrap.fill(signature, LINE_LENGTH - len(INDENT) - 6, initial_indent=".bt: ",
                        subsequent_indent="     ", break_long_words=False, break_on_hyphens=False)
    return f"{text}\n\n{sig}" if text else sig


def check_class(module: Module, c: CheckDef) -> LeafClass:
    attrs_namer = module.attributes[c.name]
    attrs = {p.name: attrs_namer(("param", p.name), p.name) for p in c.params}
    body = Body(module, attrs, {}, {}, module.m.variables)
    reads = tuple(v.name for v in _read_order([c.expr]))
    lines = [f"{INDENT}def update(self) -> Status:"]
    code = [f"{body.var(v)} = read_key(self.blackboard, {py_str(v.name)})" for v in _read_order([c.expr])]
    code += [f"if {body.expr(c.expr, OR)}:", f"{INDENT}return Status.SUCCESS", "return Status.FAILURE"]
    lines += [INDENT * 2 + ln for ln in code]
    doc = _class_doc(c.doc, f"check {c.name}{_params_text(c.params)} = {bt_expr(c.expr)}")
    cls = LeafClass(module.classes[c.name], c.name, "Check", docstring(doc, INDENT), reads, ())
    cls.init = _init_lines(c.params, attrs, [])
    cls.methods.append(lines)
    return cls


def _init_lines(params, attrs, local_lines: list[str]) -> list[str]:
    if not params and not local_lines:
        return []
    sig = ", ".join(f"{attrs[p.name]}: {_annotation(p.type)}" for p in params)
    head = f"{INDENT}def __init__(self, path: str, context: Context"
    head += f", *, {sig}) -> None:" if params else ") -> None:"
    lines = [head, f"{INDENT * 2}super().__init__(path, context)"]
    lines += [f"{INDENT * 2}self.{attrs[p.name]} = {attrs[p.name]}" for p in params]
    lines += [INDENT * 2 + ln for ln in local_lines]
    return lines


def action_class(module: Module, a: ActionDef) -> LeafClass:
    attrs_namer = module.attributes[a.name]
    attrs = {p.name: attrs_namer(("param", p.name), p.name) for p in a.params}
    attrs.update({v.name: attrs_namer(("local", v.name), v.name) for v in a.locals})
    points = list(choices_of(a.body))
    decide = {}
    for s in points:
        label = s.label if isinstance(s, Return) else s.value.label
        decide[label] = attrs_namer(("decide", label), "decide_" + label.replace(".", "_"))
    locals_ = {v.name: v for v in a.locals}
    head = f"action {a.name}{_params_text(a.params)}"
    head += f" reads {', '.join(a.reads)}" if a.reads else ""
    head += f" writes {', '.join(a.writes)}" if a.writes else ""
    doc = _class_doc(a.doc, head)
    cls = LeafClass(module.classes[a.name], a.name, "Action", docstring(doc, INDENT), a.reads, a.writes)
    cls.locals_table = [(v.name, attrs[v.name]) for v in a.locals]
    local_lines = []
    for v in a.locals:
        fixed, allowed = initial_of(v)
        if allowed is None:
            local_lines.append(f"self.{attrs[v.name]} = {literal(fixed)}")
        else:
            local_lines.append(f"self.{attrs[v.name]} = None  # the mission's initial values choose it")
    cls.init = _init_lines(a.params, attrs, local_lines)
    body = Body(module, attrs, decide, locals_, module.m.variables)
    code = [INDENT * 2 + ln for ln in body.prologue(a.body)] + body.stmts(a.body, 2)
    cls.methods.append([f"{INDENT}def update(self) -> Status:", *code])
    if a.on_halt:
        halt = Body(module, attrs, {}, locals_, module.m.variables)
        code = [INDENT * 2 + ln for ln in halt.prologue(a.on_halt)] + halt.stmts(a.on_halt, 2)
        doc = doc_text(a.on_halt_doc) or "The action's on_halt statements: run when it is halted."
        cls.methods.append([f"{INDENT}def on_halt(self) -> None:", *docstring(doc, INDENT * 2), *code])
    for s in points:
        if isinstance(s, Return):
            label, ann = s.label, "Status"
            written = "return " + " | ".join(st.value for st in s.statuses)
        else:
            label = s.value.label
            decl = locals_.get(s.target) if s.scope is Scope.LOCAL else module.m.variables[s.target]
            ann = _annotation(decl.type)
            written = f"{s.target} := {bt_choice(s.value)}"
        text = (f"Hook `{a.name}.{label}` for `{written}`: one of `allowed`.\n\n"
                f"Override it, or register a callable as hooks[\"{a.name}.{label}\"] (every instance)\n"
                f"or hooks[\"<leaf path>.{label}\"] (one instance).")
        cls.methods.append([
            f"{INDENT}def {decide[label]}(self, allowed) -> {ann}:",
            *docstring(text, INDENT * 2),
            f"{INDENT * 2}return self.ask({py_str(label)}, allowed)",
        ])
    return cls


# ---- the tree ---------------------------------------------------------------------------------


_DECORATORS = {
    DecoratorKind.INVERTER: "Inverter",
    DecoratorKind.SUCCESS_IS_FAILURE: "SuccessIsFailure",
    DecoratorKind.FAILURE_IS_SUCCESS: "FailureIsSuccess",
    DecoratorKind.FAILURE_IS_RUNNING: "FailureIsRunning",
    DecoratorKind.RUNNING_IS_FAILURE: "RunningIsFailure",
    DecoratorKind.RUNNING_IS_SUCCESS: "RunningIsSuccess",
    DecoratorKind.SUCCESS_IS_RUNNING: "SuccessIsRunning",
    DecoratorKind.REPEAT: "Repeat",
    DecoratorKind.RETRY: "Retry",
    DecoratorKind.ONE_SHOT: "OneShot",
}

_ONE_SHOT = {
    OneShotPolicy.ON_SUCCESS: "py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION",
    OneShotPolicy.ON_COMPLETION: "py_trees.common.OneShotPolicy.ON_COMPLETION",
}


class TreeWriter:
    """The body of `create_root`: leaf classes looked up, selected children hoisted, the root."""

    def __init__(self, m: Mission, module: Module):
        self.m = m
        self.module = module
        self.names = PyNamer(RESERVED)
        self.prelude: list[str] = []
        used = list(dict.fromkeys(n.definition for n in m.nodes if isinstance(n, Leaf)))
        self.lookups = []
        for d in used:
            var = self.names(("class", d), d)
            self.lookups.append(f"{var} = behaviours.get({py_str(d)}, leaves.{module.classes[d]})")

    def node(self, n: Node):
        if isinstance(n, Leaf):
            args: list[tuple[str, object]] = [("", py_str(n.path)), ("", "context")]
            params = (self.m.check_defs.get(n.definition) or self.m.action_defs[n.definition]).params
            values = n.arg_values
            namer = self.module.attributes[n.definition]
            for p in params:
                args.append((namer(("param", p.name), p.name), literal(values[p.name])))
            return PCall(self.names.names[("class", n.definition)], args)
        if isinstance(n, Composite):
            cls = "Sequence" if n.kind is CompositeKind.SEQUENCE else "Selector"
            return PCall(f"py_trees.composites.{cls}", [
                ("name", py_str(n.name)), ("memory", literal(n.memory)),
                ("children", PList([self.node(c) for c in n.children])),
            ])
        if isinstance(n, Parallel):
            if n.policy is ParallelPolicy.SUCCESS_ON_SELECTED:
                kids = []
                by_name = {}
                for c in n.children:
                    if c.name in n.selected:  # type: ignore[attr-defined]
                        var = self.names(("node", c.path), c.name)  # type: ignore[attr-defined]
                        self.prelude += fit(self.node(c), 1, f"{var} = ")
                        by_name[c.name] = var  # type: ignore[attr-defined]
                        kids.append(var)
                    else:
                        kids.append(self.node(c))
                selected = PList([by_name[s] for s in n.selected])
                policy = PCall("py_trees.common.ParallelPolicy.SuccessOnSelected",
                               [("children", selected), ("synchronise", literal(n.synchronise))])
            else:
                kids = [self.node(c) for c in n.children]
                if n.policy is ParallelPolicy.SUCCESS_ON_ALL:
                    policy = PCall("py_trees.common.ParallelPolicy.SuccessOnAll",
                                   [("synchronise", literal(n.synchronise))])
                else:
                    policy = PCall("py_trees.common.ParallelPolicy.SuccessOnOne", [])
            return PCall("py_trees.composites.Parallel", [
                ("name", py_str(n.name)), ("policy", policy), ("children", PList(kids)),
            ])
        assert isinstance(n, Decorator)
        args = [("name", py_str(n.name)), ("child", self.node(n.child))]
        if n.kind is DecoratorKind.TIMEOUT:
            return PCall("runtime.TickTimeout", [*args, ("ticks", str(n.count_value))])
        if n.kind is DecoratorKind.REPEAT:
            args.append(("num_success", str(n.count_value)))
        elif n.kind is DecoratorKind.RETRY:
            args.append(("num_failures", str(n.count_value)))
        elif n.kind is DecoratorKind.ONE_SHOT:
            args.append(("policy", _ONE_SHOT[n.policy]))  # type: ignore[index]
        return PCall(f"py_trees.decorators.{_DECORATORS[n.kind]}", args)


# ---- the package ------------------------------------------------------------------------------


def _variable_entry(v: VarDecl, module: Module) -> list[str]:
    fixed, allowed = initial_of(v)
    args = [("", py_str(v.name)), ("", literal(domain_of(v.type)))]
    if allowed is None:
        args.append(("initial", literal(fixed)))
    else:
        args.append(("initial_allowed", literal(allowed)))
    return fit(PCall("runtime.Variable", args), 1, "", ",")


def _assumes(m: Mission, module: Module) -> list[str]:
    if not m.environment.assumes:
        return []
    names = PyNamer(RESERVED)
    printer = PyExpr(lambda v: names(v.name, v.name), lambda n: n, lambda c: f"leaves.{module.const(c)}",
                     "runtime.")
    exprs = [a.expr for a in m.environment.assumes]
    lines = [f"{names(v.name, v.name)} = env[{py_str(v.name)}]" for v in _read_order(exprs)]
    lines.append("broken = []")
    for a in m.environment.assumes:
        e = a.expr
        broken = printer(e.arg, OR) if isinstance(e, Unary) and e.op is UnOp.NOT else f"not {printer(e, NOT)}"
        lines += [f"if {broken}:", f"{INDENT}broken.append({py_str(a.name)})"]
    lines.append("return broken")
    return lines


def _environment_update(m: Mission, module: Module) -> list[str]:
    """The body of `update_environment(env, blackboard, pick)`: the update block on a dict."""
    env_vars = {v.name: v for v in m.environment.vars}
    printer = PyExpr(
        lambda v: f"env[{py_str(v.name)}]" if v.scope is Scope.ENVIRONMENT else f"blackboard({py_str(v.name)})",
        lambda n: n, lambda c: f"leaves.{module.const(c)}", "runtime.")

    def value(s: Assign) -> str:
        t = env_vars[s.target].type
        c = s.value
        if isinstance(c, Exactly):
            text = printer(c.expr)
            checked = isinstance(t, IntType) and not int_within(c.expr.type, t.lo, t.hi)
        elif isinstance(c, OneOf):
            items = [printer(i) for i in c.items]
            allowed = f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})"
            text = f"pick({py_str(c.label)}, {allowed})"
            checked = isinstance(t, IntType) and not all(int_within(i.type, t.lo, t.hi) for i in c.items)
        elif isinstance(c, InRange):
            hi = str(c.hi.value + 1) if isinstance(c.hi, IntLit) else f"{printer(c.hi, SUM)} + 1"
            text = f"pick({py_str(c.label)}, range({printer(c.lo)}, {hi}))"
            checked = isinstance(t, IntType) and not (int_within(c.lo.type, t.lo, t.hi)
                                                      and int_within(c.hi.type, t.lo, t.hi))
        else:
            text = f"pick({py_str(c.label)}, {module.domain_text(t, 'leaves.')})"
            checked = False
        if checked:
            text = f"runtime.check_range({py_str(s.target)}, {text}, {t.lo}, {t.hi})"
        return text

    def stmts(body, depth: int) -> list[str]:
        pad = INDENT * depth
        out: list[str] = []
        for s in body:
            if isinstance(s, Assign):
                out.append(f"{pad}env[{py_str(s.target)}] = {value(s)}")
            elif isinstance(s, If):
                for i, (cond, sub) in enumerate(s.branches):
                    out.append(f"{pad}{'if' if i == 0 else 'elif'} {printer(cond, OR)}:")
                    out.extend(stmts(sub, depth + 1) or [pad + INDENT + "pass"])
                if s.orelse:
                    out.append(f"{pad}else:")
                    out.extend(stmts(s.orelse, depth + 1))
        return out

    return stmts(m.environment.update, 0)


def _free_environment(m: Mission) -> list[str]:
    assigned = {s.target for s in walk_stmts(m.environment.update) if isinstance(s, Assign)}
    return [v.name for v in m.environment.vars if v.name not in assigned]


def _runtime_source() -> str:
    return (resources.files("bt_dsl.codegen") / "runtime" / "py_trees_runtime.py").read_text(encoding="utf-8")


def emit(mission: Mission, options: EmitOptions | None = None) -> dict[str, str]:
    """The files of the mission's package, by path relative to the output folder.
    `options.extra["package"]` overrides the package name (default: the mission's name)."""
    options = options or EmitOptions(source_name=mission.source)
    source = options.source_name if options.source_name != "<input>" else mission.source
    package = options.extra.get("package") or package_name(mission, source)
    header = [f"# {ln}" for ln in header_lines(source, TARGET, mission.overridden_consts)]
    module = Module(mission)
    classes = [check_class(module, c) for c in mission.checks]
    classes += [action_class(module, a) for a in mission.actions]
    tree = TreeWriter(mission, module)
    root_lines = fit(tree.node(mission.root), 1, "return ")
    local_entries = []
    for leaf in mission.leaves:
        a = mission.action_defs.get(leaf.definition)
        if a is None:
            continue
        attrs = dict(next(c for c in classes if c.definition == a.name).locals_table)
        for v in a.locals:
            fixed, allowed = initial_of(v)
            args = [("", py_str(leaf.path)), ("", py_str(v.name)), ("", py_str(attrs[v.name])),
                    ("", literal(domain_of(v.type)))]
            args.append(("initial", literal(fixed)) if allowed is None else ("initial_allowed", literal(allowed)))
            local_entries += fit(PCall("runtime.Local", args), 1, "", ",")
    view = dict(
        header=header,
        package=package,
        mission=mission.name or package,
        mission_doc=doc_text(mission.doc),
        source=source,
        consts=module.consts,
        enums=module.enums,
        classes=classes,
        lookups=tree.lookups,
        prelude=tree.prelude,
        root=root_lines,
        node_paths=[py_str(n.path) for n in mission.nodes],  # type: ignore[attr-defined]
        blackboard=[ln for v in mission.blackboard for ln in _variable_entry(v, module)],
        environment=[ln for v in mission.environment.vars for ln in _variable_entry(v, module)],
        locals=local_entries,
        assumes=_assumes(mission, module),
        env_update=_environment_update(mission, module),
        free_env=[py_str(n) for n in _free_environment(mission)],
        py_str=py_str,
        docstring=docstring,
        hooks=_hook_names(mission),
    )
    files = {
        f"{package}/__init__.py": render("py_trees/__init__.py.j2", **view),
        f"{package}/behaviours.py": _behaviours(view),
        f"{package}/tree.py": render("py_trees/tree.py.j2", **view),
        f"{package}/__main__.py": render("py_trees/__main__.py.j2", **view),
        f"{package}/runtime.py": "\n".join(header) + "\n" + _runtime_source(),
    }
    return files


#: what behaviours.py may import from the package's runtime
RUNTIME_NAMES = ("Action", "Check", "Context", "Status", "read_key", "write_key")


def _behaviours(view: dict) -> str:
    """behaviours.py, importing from the runtime only the names its classes use (a first
    rendering with every name tells which)."""
    marker = "from .runtime import "
    full = render("py_trees/behaviours.py.j2", **view, runtime_imports=RUNTIME_NAMES)
    body = full.split(marker, 1)[1].split("\n", 1)[1]  # a tree without leaves imports nothing
    used = [n for n in RUNTIME_NAMES if re.search(rf"\b{n}\b", body)]
    return render("py_trees/behaviours.py.j2", **view, runtime_imports=used)


def _hook_names(m: Mission) -> list[str]:
    """Every hook the mission may ask, as `<definition>.<label>` (for the package docstring)."""
    out = []
    for a in m.actions:
        for s in choices_of(a.body):
            label = s.label if isinstance(s, Return) else s.value.label
            out.append(f"{a.name}.{label}")
    return out
