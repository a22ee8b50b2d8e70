"""The SMV backend: a mission as one NuSMV 2.5 / nuXmv module, one transition per tick.

The encoding:

- **State** (`VAR`): blackboard and environment variables, action-leaf locals, and the
  memory py_trees keeps between ticks as far as a later tick reads it: whether a node's
  py_trees status is RUNNING (nodes that can run; the full status for the children of a
  synchronised parallel, which skips children that succeeded), the current child of
  selectors and of sequences with memory while RUNNING, the counters of `repeat` / `retry`
  / `timeout` while RUNNING, the final status of `one_shot`; then the *observed* status of
  the nodes that specs or fairness constraints read (this tick's status, `invalid` when
  not ticked), `started` (FALSE only in state 0) and, when some tick can fault, `rt_err`.
  The memory is normalised as the interpreter's (`bt_dsl.interp.state`) so that equal
  futures give equal states. `extra["py_trees_status"] = "full"` and `extra["observe"] =
  "all"` keep every status: the interpreter's exact state (tests compare the two).
- **A transition is a tick.** State k is observed after tick k: the environment sensed at
  tick k, the blackboard after tick k, the statuses of tick k. The tick is a chain of
  DEFINEs (all named `__...`, which NuSMV hides in traces) computed from the state at the
  start of the tick and the sensed environment `next(env)`: the py_trees `tick()` and
  `stop()` of every node, executed symbolically under a guard (the condition that this
  code runs), each write staged as a new DEFINE that later nodes read. `next(var)` is the
  last staged value.
- **Nondeterministic choices** of leaves (`x := {..}`, `lo..hi`, `any`, `return a | b`) are
  IVARs, one per choice point and leaf; the value taken is the IVAR's when it is one of the
  allowed options and the first option otherwise, so every option is reachable, no
  transition is blocked, and a counterexample's inputs give the choices back (the same
  rule maps them to the interpreter's options). The environment's update choices are IVARs
  too; free environment variables have no `next()` (any value); `assume`s are `INVAR`s.
- **Run-time faults** (a value outside a declared range, division by zero, an empty range
  choice) never reach NuSMV's own range check: every `next()` is range-safe in every state,
  and a fault sets `rt_err`. The faulting state is absorbing (nothing changes any more);
  the built-in `INVARSPEC range_ok := !rt_err` reports it with a trace; invariants are
  checked in fault-free states; `JUSTICE !rt_err` restricts LTL and CTL to fault-free runs
  (a faulting run is not a run of the mission, as in the interpreter).
- Specs: `INVARSPEC` (`started ->` unless `initially`), `LTLSPEC`, `CTLSPEC`, each with a
  NuSMV `NAME` and a comment naming the `.bt` spec and its line; `fair` is `JUSTICE`.

The output uses only what NuSMV 2.5.4 and nuXmv both accept (no min/max/abs, `case` always
ends with `TRUE :`) and is deterministic: everything is emitted in model order.
`translate(mission, options)` returns the text and the symbol table (`SmvModel`) that
`bt_dsl.verify.external` uses to map NuSMV's traces back to `.bt` names.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass
from typing import Any, Callable

from bt_dsl.backends import EmitOptions
from bt_dsl.codegen import SMV_RESERVED, Namer, ascii_identifier, header_lines, render
from bt_dsl.model import (
    AnyValue,
    Assign,
    BinOp,
    Binary,
    BoolLit,
    BoolType,
    Call,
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
    LeafKind,
    Mission,
    NodeAttr,
    NodeRef,
    OneOf,
    Parallel,
    ParallelPolicy,
    ParamRef,
    Return,
    Scope,
    SpecKind,
    Status,
    StatusLit,
    Temporal,
    TemporalOp,
    Type,
    UnOp,
    Unary,
    VarDecl,
    VarRef,
    walk,
)
from bt_dsl.model.tree import ONE_SHOT_ENDS, STATUS_REMAP

#: what this backend can express: everything the model has (no "unsupported" diagnostics)
CAPABILITIES = frozenset({
    "sequence", "selector", "parallel", "decorators", "actions", "checks", "locals", "on_halt",
    "nondeterminism", "environment_update", "assume", "fair", "invariant", "ltl", "ctl",
})

TRUE, FALSE = "TRUE", "FALSE"
S, F, R, INV = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID
ENVIRONMENT = "environment"

_EQ = re.compile(r"\(([A-Za-z0-9_$#\-]+) (=|!=) ([A-Za-z0-9_$#\-]+)\)")
_ATOM = re.compile(r"-?[0-9]+|[A-Za-z_][A-Za-z0-9_$#]*|next\([A-Za-z_][A-Za-z0-9_$#]*\)")


# ---- the symbol table handed to readers of the emitted SMV ----------------------------

class VarKind(enum.Enum):
    BLACKBOARD = "blackboard"
    ENVIRONMENT = "environment"
    LOCAL = "local"
    STATUS = "status"  # observed status of a node in this tick
    PT_STATUS = "py_trees_status"  # py_trees-internal status
    PT_RUNNING = "py_trees_running"  # whether the py_trees-internal status is RUNNING
    CHILD = "current_child"  # -1 = none
    COUNTER = "counter"
    FINAL = "one_shot_final"  # invalid = none yet
    STARTED = "started"
    FAULT = "rt_err"
    CHOICE = "choice"  # an IVAR of a leaf's choice point
    ENV_CHOICE = "env_choice"  # an IVAR of the environment update


@dataclass(frozen=True)
class SmvVar:
    """One SMV variable: what it stands for in the mission and how to read its values."""

    smv: str
    kind: VarKind
    name: str  # .bt name: variable, `leaf/path.local`, node path, or "" for internals
    type: Type | None
    label: str = ""  # choice label for CHOICE / ENV_CHOICE
    #: SMV value text -> model value, for enums and statuses
    decode: tuple[tuple[str, Any], ...] = ()

    def value(self, text: str) -> Any:
        """The model value of an SMV value text as NuSMV prints it."""
        text = text.strip()
        for t, v in self.decode:
            if t == text:
                return v
        if text == "TRUE":
            return True
        if text == "FALSE":
            return False
        if re.fullmatch(r"-?[0-9]+", text):
            return int(text)
        raise ValueError(f"unexpected value {text!r} of SMV variable {self.smv}")


@dataclass(frozen=True)
class SmvSpec:
    name: str  # .bt name, or "range_ok"
    kind: str  # "invariant" | "ltl" | "ctl"
    smv: str  # the NuSMV NAME
    source: str  # file:line
    initially: bool = False
    builtin: bool = False


@dataclass(frozen=True)
class SmvModel:
    """The emitted text and how its names map back to the mission."""

    text: str
    file_name: str
    variables: tuple[SmvVar, ...]
    specs: tuple[SmvSpec, ...]
    #: whether some tick can fault (then `rt_err` exists and is absorbing)
    has_faults: bool
    #: node path -> SMV variable holding its observed status (observed nodes only)
    status_vars: tuple[tuple[str, str], ...]
    #: node path -> internal DEFINE that holds its status in the tick being computed
    status_defines: tuple[tuple[str, str], ...]
    #: a BDD variable order (NuSMV `-i` file lines): the order in which a tick reads them
    order: tuple[str, ...] = ()
    #: node path -> how much of its py_trees status is state: "full", "running" or "none"
    py_trees_memory: tuple[tuple[str, str], ...] = ()

    @property
    def order_file_name(self) -> str:
        return self.file_name[: -len(".smv")] + ".ord"

    @property
    def order_text(self) -> str:
        return "".join(f"{v}\n" for v in self.order)

    def var(self, smv: str) -> SmvVar | None:
        return self._by_smv.get(smv)

    @property
    def _by_smv(self) -> dict[str, SmvVar]:
        d = self.__dict__.get("_by_smv_cache")
        if d is None:
            d = {v.smv: v for v in self.variables}
            object.__setattr__(self, "_by_smv_cache", d)
        return d


# ---- expression text helpers (constant folding keeps the output small) ------------------

def _paren(s: str) -> str:
    bare = s[1:] if s.startswith("!") else s
    return s if _ATOM.fullmatch(bare) or _wrapped(bare) else f"({s})"


def _wrapped(s: str) -> bool:
    if not (s.startswith("(") and s.endswith(")")):
        return False
    depth = 0
    for i, ch in enumerate(s):
        depth += ch == "("
        depth -= ch == ")"
        if depth == 0 and i < len(s) - 1:
            return False
    return True


def AND(*xs: str) -> str:
    out: list[str] = []
    for x in xs:
        if x == FALSE:
            return FALSE
        if x == TRUE or x in out:
            continue
        out.append(x)
    if not out:
        return TRUE
    if len(out) == 1:
        return out[0]
    return "(" + " & ".join(_paren(x) for x in out) + ")"


def OR(*xs: str) -> str:
    out: list[str] = []
    for x in xs:
        if x == TRUE:
            return TRUE
        if x == FALSE or x in out:
            continue
        out.append(x)
    if not out:
        return FALSE
    if len(out) == 1:
        return out[0]
    return "(" + " | ".join(_paren(x) for x in out) + ")"


def NOT(x: str) -> str:
    if x == TRUE:
        return FALSE
    if x == FALSE:
        return TRUE
    m = _EQ.fullmatch(x)
    if m:
        return f"({m.group(1)} {'!=' if m.group(2) == '=' else '='} {m.group(3)})"
    if x.startswith("!") and (_ATOM.fullmatch(x[1:]) or _wrapped(x[1:])):
        return x[1:]
    return "!" + _paren(x)


def CASE(pairs: list[tuple[str, str]], default: str) -> str:
    kept: list[tuple[str, str]] = []
    for g, v in pairs:
        if g == FALSE:
            continue
        if g == TRUE:
            default = v
            break
        kept.append((g, v))
    while kept and kept[-1][1] == default:
        kept.pop()
    if not kept:
        return default
    body = " ".join(f"{g} : {v};" for g, v in kept)
    return f"(case {body} TRUE : {default}; esac)"


def ITE(c: str, a: str, b: str) -> str:
    if a == b:
        return a
    if a == TRUE and b == FALSE:
        return c
    if a == FALSE and b == TRUE:
        return NOT(c)
    if a == TRUE:
        return OR(c, b)
    if a == FALSE:
        return AND(NOT(c), b)
    return CASE([(c, a)], b)


# ---- the symbolic machine --------------------------------------------------------------

class _Sym:
    """DEFINE allocation and the current (staged) value of every mutable cell."""

    def __init__(self, consts: set[str]):
        self.defines: list[tuple[str, str]] = []  # (name, expr)
        self.comments: dict[int, str] = {}  # index in defines -> comment before it
        self.by_text: dict[str, str] = {}
        self.counters: dict[str, int] = {}
        self.cells: dict[tuple, str] = {}
        self.consts = consts  # symbolic constants (enum members, statuses)
        self._pending_comment = ""

    def comment(self, text: str) -> None:
        self._pending_comment = text

    def define(self, text: str, hint: str, share: bool = True) -> str:
        """A DEFINE for `text` (an atom is returned as is); equal texts share one DEFINE
        unless `share` is False (a name a reader looks up, such as a node's status)."""
        if share and (_ATOM.fullmatch(text) or text in (TRUE, FALSE)):
            return text
        hit = self.by_text.get(text) if share else None
        if hit is not None:
            return hit
        k = self.counters.get(hint, 0) + 1
        self.counters[hint] = k
        name = f"__{hint}_{k}"
        if self._pending_comment:
            self.comments[len(self.defines)] = self._pending_comment
            self._pending_comment = ""
        self.defines.append((name, text))
        self.by_text.setdefault(text, name)
        return name

    def is_const(self, s: str) -> bool:
        return s in (TRUE, FALSE) or s in self.consts or bool(re.fullmatch(r"-?[0-9]+", s))

    def eq(self, a: str, b: str) -> str:
        if a == b:
            return TRUE
        if self.is_const(a) and self.is_const(b):
            return FALSE
        return f"({_paren(a)} = {_paren(b)})"

    def ne(self, a: str, b: str) -> str:
        e = self.eq(a, b)
        if e in (TRUE, FALSE):
            return NOT(e)
        return f"({_paren(a)} != {_paren(b)})"

    def get(self, cell: tuple) -> str:
        return self.cells[cell]

    def set(self, cell: tuple, value: str, guard: str, hint: str) -> None:
        if guard == FALSE:
            return
        old = self.cells[cell]
        new = value if guard == TRUE else ITE(guard, value, old)
        self.cells[cell] = self.define(new, hint)


# ---- names ----------------------------------------------------------------------------

def smv_name(namer: Namer, key: object, name: str) -> str:
    """A user-visible SMV identifier: never starting with `_` (NuSMV hides `__` names)."""
    base = ascii_identifier(name.replace(".", "_"))
    if base.startswith("_"):
        base = "v" + base
    return namer(key, base)


def node_short_names(paths: list[str]) -> dict[str, str]:
    """Each path's shortest trailing part that no other path ends with, joined by `__`."""
    parts = {p: p.split("/") for p in paths}
    out = {}
    for p, ps in parts.items():
        for k in range(1, len(ps) + 1):
            tail = ps[-k:]
            if sum(1 for q in parts.values() if q[-k:] == tail) == 1:
                out[p] = "__".join(ascii_identifier(x) for x in tail)
                break
        else:
            out[p] = "__".join(ascii_identifier(x) for x in ps)
    return out


# ---- the translation --------------------------------------------------------------------

@dataclass
class _NodeInfo:
    index: int
    node: Any
    path: str
    children: tuple[int, ...]
    short: str


class _Translator:
    def __init__(self, m: Mission, options: EmitOptions, faults: bool = True):
        if m.root is None:
            raise ValueError("the mission has no tree (was it checked?)")
        self.m = m
        self.options = options
        self.faults = faults
        self.observe_all = options.extra.get("observe", "specs") == "all"
        self.namer = Namer(SMV_RESERVED)
        self.vars: list[SmvVar] = []
        self.var_lines: list[tuple[str, str, str]] = []  # (name, type text, comment)
        self.ivar_lines: list[tuple[str, str, str]] = []
        self.faults_env: list[str] = []
        self.faults_tree: list[str] = []
        # nodes in pre-order
        nodes = list(m.nodes)
        self.paths = [n.path for n in nodes]
        self.index = {p: i for i, p in enumerate(self.paths)}
        shorts = node_short_names(self.paths)
        self.parent: dict[int, int] = {}
        for n in nodes:
            for c in getattr(n, "children", ()):
                self.parent[self.index[c.path]] = self.index[n.path]
        self.info = [
            _NodeInfo(i, n, n.path, tuple(self.index[c.path] for c in getattr(n, "children", ())),
                      shorts[n.path])
            for i, n in enumerate(nodes)
        ]
        self._names()
        self.sym = _Sym(set(self.const_names()))

    # ---- naming every symbol (order fixed: statuses, enum members, variables, nodes) ----
    def _names(self) -> None:
        nm = self.namer
        self.status_const = {s: nm(("status", s.value), s.value) for s in (INV, S, F, R)}
        self.member_const: dict[tuple[str, str], str] = {}
        by_member: dict[str, str] = {}
        for e in self.m.enums:
            for mem in e.members:
                if mem not in by_member:
                    by_member[mem] = smv_name(nm, ("member", mem), mem)
                self.member_const[(e.name, mem)] = by_member[mem]
        self.bb_name = {v.name: smv_name(nm, ("bb", v.name), v.name) for v in self.m.blackboard}
        self.env_name = {v.name: smv_name(nm, ("env", v.name), v.name) for v in self.m.environment.vars}
        self.local_name: dict[tuple[str, str], str] = {}
        for inf in self.info:
            n = inf.node
            if isinstance(n, Leaf) and n.kind is LeafKind.ACTION:
                for v in self.m.action_defs[n.definition].locals:
                    self.local_name[(inf.path, v.name)] = smv_name(
                        nm, ("local", inf.path, v.name), f"{inf.short}__{v.name}")
        observed = self._observed_paths()
        self.obs_name = {p: smv_name(nm, ("obs", p), self.info[self.index[p]].short)
                         for p in self.paths if p in observed}
        self.pt_mode = self._py_trees_memory()
        self.pt_name = {inf.path: smv_name(nm, ("pt", inf.path),
                                           f"{inf.short}__{'run' if self.pt_mode[inf.index] == 'running' else 'st'}")
                        for inf in self.info if self.pt_mode[inf.index] != "none"}
        self.child_name: dict[int, str] = {}
        self.counter_name: dict[int, str] = {}
        self.final_name: dict[int, str] = {}
        #: nodes whose memory is kept only while RUNNING, and that are never RUNNING: the
        #: memory is a tick-local cell starting from its normalised value
        self.local_memory: dict[int, str] = {}
        for inf in self.info:
            n = inf.node
            runs = self.pt_mode[inf.index] != "none"
            if isinstance(n, Composite) and (n.kind is CompositeKind.SELECTOR or n.memory):
                if runs:
                    self.child_name[inf.index] = smv_name(nm, ("child", inf.path), f"{inf.short}__child")
                else:
                    self.local_memory[inf.index] = "-1"
            elif isinstance(n, Decorator) and n.kind.takes_count:
                if runs:
                    self.counter_name[inf.index] = smv_name(nm, ("count", inf.path), f"{inf.short}__count")
                else:
                    self.local_memory[inf.index] = "0"
            elif isinstance(n, Decorator) and n.kind is DecoratorKind.ONE_SHOT:
                self.final_name[inf.index] = smv_name(nm, ("final", inf.path), f"{inf.short}__final")
        self.started = smv_name(nm, ("internal", "started"), "started")
        self.rt_err = smv_name(nm, ("internal", "rt_err"), "rt_err")
        self.spec_name = {s.name: smv_name(nm, ("spec", s.name), s.name) for s in self.m.specs}
        self.range_ok = smv_name(nm, ("builtin", "range_ok"), "range_ok")

    def _py_trees_memory(self) -> list[str]:
        """How much of each node's py_trees-internal status is state: "full" (the status),
        "parallel" (the status while its synchronised parallel parent is RUNNING, else
        INVALID), "running" (whether it is RUNNING) or "none" (never RUNNING).

        py_trees reads a node's status between ticks only to ask whether it is RUNNING
        (initialise or resume; halt it when stopped), except a synchronised parallel, which
        skips its children whose status is SUCCESS -- while it runs: a parallel that starts
        resets its children first. A node that is not RUNNING has no RUNNING descendant
        (every composite and decorator stops its running children when it finishes), so
        resetting it with stop(INVALID) has no effect beyond statuses nobody reads.
        `extra["py_trees_status"] = "full"` keeps every status (the interpreter's exact state,
        for cross-checks)."""
        full = self.options.extra.get("py_trees_status", "minimal") == "full"
        modes = []
        sync_children: set[int] = set()
        for inf in self.info:
            if isinstance(inf.node, Parallel) and inf.node.synchronise:
                sync_children.update(inf.children)
        for inf in self.info:
            if full:
                modes.append("full")
            elif inf.index in sync_children:
                modes.append("parallel")
            elif R in _statuses(self.m, inf.node):
                modes.append("running")
            else:
                modes.append("none")
        return modes

    def _observed_paths(self) -> set[str]:
        if self.observe_all:
            return set(self.paths)
        out: set[str] = set()
        exprs = [s.formula for s in self.m.specs] + [f.expr for f in self.m.environment.fairs]
        for e in exprs:
            for x in walk(e):
                if isinstance(x, NodeRef):
                    out.add(x.path)
        return out

    def const_names(self) -> list[str]:
        return [*self.status_const.values(), *self.member_const.values()]

    # ---- values and types ----
    def lit(self, v: Any, t: Type | None) -> str:
        if isinstance(v, bool):
            return TRUE if v else FALSE
        if isinstance(v, int):
            return str(v)
        if isinstance(v, Status):
            return self.status_const[v]
        if isinstance(t, EnumType):
            return self.member_const[(t.name, v)]
        # an enum member whose type is not at hand: members of the same name share a constant
        for (_, mem), c in self.member_const.items():
            if mem == v:
                return c
        raise ValueError(f"no SMV constant for {v!r}")

    def type_text(self, t: Type) -> str:
        if isinstance(t, BoolType):
            return "boolean"
        if isinstance(t, IntType):
            return f"{t.lo}..{t.hi}"
        if isinstance(t, EnumType):
            return "{" + ", ".join(self.member_const[(t.name, mm)] for mm in t.members) + "}"
        return self.status_type()

    def status_type(self, statuses=(INV, S, F, R)) -> str:
        return "{" + ", ".join(self.status_const[s] for s in statuses) + "}"

    def decode_for(self, t: Type | None) -> tuple[tuple[str, Any], ...]:
        if isinstance(t, EnumType):
            return tuple((self.member_const[(t.name, mm)], mm) for mm in t.members)
        return ()

    def status_decode(self) -> tuple[tuple[str, Any], ...]:
        return tuple((c, s) for s, c in self.status_const.items())

    def add_var(self, v: SmvVar, type_text: str, comment: str, ivar: bool = False) -> None:
        self.vars.append(v)
        (self.ivar_lines if ivar else self.var_lines).append((v.smv, type_text, comment))

    # ---- expressions ----
    def expr(self, e: Expr, read: Callable[[Expr], str], faults: list[str], guard: str) -> str:
        """SMV text of `e`; evaluation faults (division by zero) under `guard` go to `faults`,
        with the short-circuit order of `bt_dsl.model.evaluate`."""
        sym = self.sym
        x = lambda a, g=guard: self.expr(a, read, faults, g)  # noqa: E731
        match e:
            case BoolLit(value=v):
                return TRUE if v else FALSE
            case IntLit(value=v):
                return str(v)
            case StatusLit(value=v):
                return self.status_const[v]
            case ConstRef(value=v):
                return self.lit(v, e.type)
            case EnumLit(enum=en, member=mem):
                return self.member_const[(en, mem)]
            case VarRef() | ParamRef() | NodeRef():
                return read(e)
            case Unary(op=UnOp.NOT, arg=a):
                return NOT(x(a))
            case Unary(op=UnOp.NEG, arg=a):
                t = x(a)
                return str(-int(t)) if re.fullmatch(r"-?[0-9]+", t) else f"(-{_paren(t)})"
            case Binary(op=BinOp.AND, left=l, right=r):
                lt = x(l)
                return AND(lt, x(r, AND(guard, lt)))
            case Binary(op=BinOp.OR, left=l, right=r):
                lt = x(l)
                return OR(lt, x(r, AND(guard, NOT(lt))))
            case Binary(op=BinOp.IMPLIES, left=l, right=r):
                lt = x(l)
                return OR(NOT(lt), x(r, AND(guard, lt)))
            case Binary(op=op, left=l, right=r):
                lt, rt = x(l), x(r)
                if op is BinOp.EQ or op is BinOp.IFF:
                    return sym.eq(lt, rt) if op is BinOp.EQ else f"({_paren(lt)} <-> {_paren(rt)})"
                if op is BinOp.NE:
                    return sym.ne(lt, rt)
                if op in (BinOp.DIV, BinOp.MOD):
                    if rt == "0":
                        faults.append(guard)
                        return "0"
                    if not re.fullmatch(r"-?[0-9]+", rt):
                        faults.append(AND(guard, sym.eq(rt, "0")))
                        rt = ITE(sym.eq(rt, "0"), "1", rt)
                    word = "/" if op is BinOp.DIV else "mod"
                    return f"({_paren(lt)} {word} {_paren(rt)})"
                word = {BinOp.LT: "<", BinOp.LE: "<=", BinOp.GT: ">", BinOp.GE: ">=",
                        BinOp.ADD: "+", BinOp.SUB: "-", BinOp.MUL: "*"}[op]
                return f"({_paren(lt)} {word} {_paren(rt)})"
            case Ite(cond=c, then=t, other=o):
                ct = x(c)
                return ITE(ct, x(t, AND(guard, ct)), x(o, AND(guard, NOT(ct))))
            case InSet(elem=el, items=items):
                et = x(el)
                terms: list[str] = []
                for it in items:
                    terms.append(sym.eq(et, x(it, AND(guard, NOT(OR(*terms))))))
                return OR(*terms)
            case Call(func=Func.COUNT, args=args):
                return "(" + " + ".join(f"toint({x(a)})" for a in args) + ")"
            case Call(func=Func.ABS, args=(a,)):
                t = sym.define(x(a), "abs")
                return ITE(f"({t} < 0)", f"(-{t})", t)
            case Call(func=Func.MIN | Func.MAX, args=args):
                cmp = "<=" if e.func is Func.MIN else ">="
                acc = sym.define(x(args[0]), e.func.value)
                for a in args[1:]:
                    b = sym.define(x(a), e.func.value)
                    acc = sym.define(ITE(f"({acc} {cmp} {b})", acc, b), e.func.value)
                return acc
            case Temporal():
                raise ValueError("temporal operators belong to specs")
        raise TypeError(f"cannot translate {type(e).__name__}")

    # ---- statements (action bodies, on_halt, the environment update) ----
    def stmts(self, stmts, guard: str, ctx: "_StmtCtx") -> None:
        sym = self.sym
        for s in stmts:
            g = AND(guard, NOT(sym.get(ctx.done)))
            if g == FALSE:
                return
            if isinstance(s, Assign):
                self.assign(s, g, ctx)
            elif isinstance(s, If):
                taken: list[str] = []
                for cond, body in s.branches:
                    gi = sym.define(AND(g, NOT(OR(*taken))), "if")
                    c = sym.define(self.expr(cond, ctx.read, ctx.faults, gi), "cond")
                    self.stmts(body, sym.define(AND(gi, c), "if"), ctx)
                    taken.append(c)
                if s.orelse:
                    self.stmts(s.orelse, sym.define(AND(g, NOT(OR(*taken))), "if"), ctx)
            elif isinstance(s, Return):
                statuses = tuple(dict.fromkeys(s.statuses))
                if len(statuses) == 1:
                    value = self.status_const[statuses[0]]
                else:
                    iv = ctx.choice_var(s.label, None, statuses)
                    opts = [self.status_const[x] for x in statuses]
                    value = ITE(OR(*(sym.eq(iv, o) for o in opts)), iv, opts[0])
                sym.set(ctx.result, value, g, "ret")
                sym.set(ctx.done, TRUE, g, "done")

    def assign(self, s: Assign, g: str, ctx: "_StmtCtx") -> None:
        sym = self.sym
        t = ctx.target_type(s)
        cell = ctx.cell(s)
        c = s.value
        hint = ascii_identifier(s.target)
        if isinstance(c, Exactly):
            value = sym.define(self.expr(c.expr, ctx.read, ctx.faults, g), hint)
            vtype = c.expr.type
        elif isinstance(c, OneOf):
            items = []
            for it in c.items:  # every item is evaluated before the pick (faults included)
                items.append(sym.define(self.expr(it, ctx.read, ctx.faults, g), hint))
            consts = [i for i in items if sym.is_const(i)]
            domain = list(dict.fromkeys(items))
            if len(consts) == len(items) and len(domain) == 1:
                value = domain[0]  # one option: nothing to choose (the interpreter asks anyway)
            elif len(consts) == len(items):
                iv = ctx.choice_var(c.label, t, None, domain=domain)
                value = iv
            else:
                iv = ctx.choice_var(c.label, self._widest(t, [it.type for it in c.items]), None)
                first = items[0]
                value = sym.define(ITE(OR(*(sym.eq(iv, i) for i in items)), iv, first), hint)
            vtype = _widen_all([it.type for it in c.items]) or t
        elif isinstance(c, InRange):
            lo = sym.define(self.expr(c.lo, ctx.read, ctx.faults, g), hint)
            hi = sym.define(self.expr(c.hi, ctx.read, ctx.faults, g), hint)
            lt, ht = c.lo.type, c.hi.type
            dlo = lt.lo if isinstance(lt, IntType) else 0
            dhi = ht.hi if isinstance(ht, IntType) else 0
            dlo, dhi = min(dlo, dhi), max(dlo, dhi)
            if sym.is_const(lo) and sym.is_const(hi) and int(lo) > int(hi):
                ctx.faults.append(g)
            elif not (sym.is_const(lo) and sym.is_const(hi)):
                ctx.faults.append(AND(g, f"({lo} > {hi})"))
            if sym.is_const(lo) and sym.is_const(hi) and int(lo) == int(hi):
                value = lo  # one option
            elif sym.is_const(lo) and sym.is_const(hi) and int(lo) == dlo and int(hi) == dhi:
                value = ctx.choice_var(c.label, IntType(dlo, dhi), None)
            else:
                iv = ctx.choice_var(c.label, IntType(dlo, dhi), None)
                value = sym.define(ITE(f"({lo} <= {iv} & {iv} <= {hi})", iv, lo), hint)
            vtype = IntType(dlo, dhi)
        elif isinstance(c, AnyValue):
            value = ctx.choice_var(c.label, t, None)
            vtype = t
        else:  # pragma: no cover - the model has no other choice kind
            raise TypeError(type(c).__name__)
        if isinstance(t, IntType) and not (isinstance(vtype, IntType) and t.lo <= vtype.lo and vtype.hi <= t.hi):
            ok = sym.define(AND(f"({value} >= {t.lo})", f"({value} <= {t.hi})"), "ok")
            ctx.faults.append(AND(g, NOT(ok)))
            sym.set(cell, value, AND(g, ok), hint)
        else:
            sym.set(cell, value, g, hint)

    def _widest(self, t: Type, item_types) -> Type:
        if isinstance(t, IntType):
            w = _widen_all(item_types)
            return w if isinstance(w, IntType) else t
        return t

    # ---- the environment update ----
    def env_update(self, guard: str) -> dict[str, str]:
        """Staged environment values after the update; returns env var -> next value text."""
        sym = self.sym
        env = self.m.environment
        assigned = {s.target for s in _walk(env.update) if isinstance(s, Assign)}
        for v in env.vars:
            name = self.env_name[v.name]
            sym.cells[("env", v.name)] = name if v.name in assigned else f"next({name})"
        sym.cells[("done", ENVIRONMENT)] = FALSE
        sym.cells[("result", ENVIRONMENT)] = FALSE

        def read(e: Expr) -> str:
            if isinstance(e, VarRef) and e.scope is Scope.ENVIRONMENT:
                return sym.get(("env", e.name))
            if isinstance(e, VarRef) and e.scope is Scope.BLACKBOARD:
                return self.bb_name[e.name]
            raise ValueError(f"the environment update cannot read {e}")

        ctx = _StmtCtx(self, ENVIRONMENT, read, self.faults_env,
                       lambda s: ("env", s.target),
                       lambda s: self.m.variables[s.target].type)
        if env.update:
            sym.comment("environment update")
            self.stmts(env.update, guard, ctx)
        return {v.name: sym.get(("env", v.name)) for v in env.vars}

    # ---- the tree ----
    def st(self, i: int) -> str:
        return self.sym.get(("st", i))

    def mem(self, i: int) -> str:
        return self.sym.get(("mem", i))

    def set_st(self, i: int, value: str, g: str) -> None:
        self.sym.set(("st", i), value, g, f"st_{self.info[i].short}")

    def set_mem(self, i: int, value: str, g: str) -> None:
        if ("mem", i) in self.sym.cells:
            self.sym.set(("mem", i), value, g, f"mem_{self.info[i].short}")

    def G(self, text: str, i: int, what: str = "go") -> str:
        return self.sym.define(text, f"{what}_{self.info[i].short}")

    def tick(self, i: int, g: str) -> None:
        if g == FALSE:
            return
        inf = self.info[i]
        n = inf.node
        self.sym.comment(f"tick of {inf.path}")
        self.go[i] = g
        if isinstance(n, Leaf):
            self.tick_leaf(inf, g)
        elif isinstance(n, Composite) and n.kind is CompositeKind.SEQUENCE:
            self.tick_sequence(inf, g)
        elif isinstance(n, Composite):
            self.tick_selector(inf, g)
        elif isinstance(n, Parallel):
            self.tick_parallel(inf, g)
        else:
            self.tick_decorator(inf, g)
        self.ret[i] = self.st(i)

    def stop(self, i: int, new: Status | str, g: str) -> None:
        """py_trees `stop(new)`; `new` is INVALID, or a status text (success or failure)."""
        if g == FALSE:
            return
        inf = self.info[i]
        n = inf.node
        sym = self.sym
        g = self.G(g, i, "stop" if new is INV else "end")
        new_text = self.status_const[new] if isinstance(new, Status) else new
        if isinstance(n, Leaf):
            if new is INV and isinstance(n, Leaf) and n.kind is LeafKind.ACTION:
                a = self.m.action_defs[n.definition]
                if a.on_halt:
                    halt = self.G(AND(g, sym.eq(self.st(i), self.status_const[R])), i, "halt")
                    self.leaf_stmts(inf, a.on_halt, halt)
            self.set_st(i, new_text, g)
        elif isinstance(n, Parallel):
            for c in inf.children:
                self.stop(c, INV, AND(g, sym.eq(self.st(c), self.status_const[R])))
            self.stop_composite(inf, new, new_text, g)
        elif isinstance(n, Composite):
            self.stop_composite(inf, new, new_text, g)
        else:
            c = inf.children[0]
            if n.kind is DecoratorKind.ONE_SHOT:
                ends = [self.status_const[x] for x in ONE_SHOT_ENDS[n.policy]]  # type: ignore[index]
                if new is not INV:
                    fin = AND(g, sym.eq(self.mem(i), self.status_const[INV]),
                              OR(*(sym.eq(new_text, e) for e in ends)))
                    self.set_mem(i, new_text, fin)
            if new is INV:
                self.stop(c, INV, g)
            else:
                self.stop(c, INV, AND(g, sym.eq(self.st(c), self.status_const[R])))
            self.set_st(i, new_text, g)

    def stop_composite(self, inf: _NodeInfo, new, new_text: str, g: str) -> None:
        i = inf.index
        if new is INV:
            self.set_mem(i, "-1", g)
            for c in inf.children:
                self.stop(c, INV, AND(g, self.sym.ne(self.st(c), self.status_const[INV])))
        self.set_st(i, new_text, g)

    def leaf_stmts(self, inf: _NodeInfo, stmts, g: str) -> str:
        """Run statements of action leaf `inf` under `g`; the returned status text."""
        sym = self.sym
        n = inf.node
        a = self.m.action_defs[n.definition]
        args = dict(n.args)
        params = {p.name: p for p in a.params}
        key = ("done", inf.path)
        sym.cells[key] = FALSE
        sym.cells[("result", inf.path)] = self.status_const[S]

        def read(e: Expr) -> str:
            if isinstance(e, VarRef):
                if e.scope is Scope.BLACKBOARD:
                    return sym.get(("bb", e.name))
                if e.scope is Scope.ENVIRONMENT:
                    return self.env_next[e.name]
                return sym.get(("loc", inf.path, e.name))
            if isinstance(e, ParamRef):
                return self.lit(args[e.name], params[e.name].type)
            raise ValueError(f"a leaf cannot read {e}")

        local_types = {v.name: v.type for v in a.locals}

        def cell(s: Assign) -> tuple:
            if s.scope is Scope.LOCAL:
                return ("loc", inf.path, s.target)
            return ("bb", s.target)

        def target_type(s: Assign) -> Type:
            if s.scope is Scope.LOCAL:
                return local_types[s.target]  # type: ignore[return-value]
            return self.m.variables[s.target].type  # type: ignore[return-value]

        ctx = _StmtCtx(self, inf.path, read, self.faults_tree, cell, target_type)
        self.stmts(stmts, g, ctx)
        return sym.get(("result", inf.path))

    def tick_leaf(self, inf: _NodeInfo, g: str) -> None:
        sym = self.sym
        n = inf.node
        i = inf.index
        if n.kind is LeafKind.CHECK:
            cdef = self.m.check_defs[n.definition]
            args = dict(n.args)
            params = {p.name: p for p in cdef.params}

            def read(e: Expr) -> str:
                if isinstance(e, VarRef) and e.scope is Scope.BLACKBOARD:
                    return sym.get(("bb", e.name))
                if isinstance(e, VarRef) and e.scope is Scope.ENVIRONMENT:
                    return self.env_next[e.name]
                if isinstance(e, ParamRef):
                    return self.lit(args[e.name], params[e.name].type)
                raise ValueError(f"a check cannot read {e}")

            c = sym.define(self.expr(cdef.expr, read, self.faults_tree, g), f"cond_{inf.short}")
            new = ITE(c, self.status_const[S], self.status_const[F])
        else:
            a = self.m.action_defs[n.definition]
            new = self.leaf_stmts(inf, a.body, g)
        new = self.G(new, i, "new")
        # Behaviour.tick: if new != RUNNING: stop(new); status = new
        for s in (S, F):
            self.stop(i, self.status_const[s], AND(g, sym.eq(new, self.status_const[s])))
        self.set_st(i, new, g)

    def tick_sequence(self, inf: _NodeInfo, g: str) -> None:
        sym = self.sym
        n, i, ch = inf.node, inf.index, inf.children
        Rc, Sc, Ic = self.status_const[R], self.status_const[S], self.status_const[INV]
        st0 = self.st(i)
        fresh = self.G(AND(g, sym.ne(st0, Rc)), i, "fresh")
        if not ch:
            self.set_mem(i, "-1", g)
            self.stop(i, S, g)
            return
        self.set_mem(i, "0", fresh)
        for c in ch:
            self.stop(c, INV, AND(fresh, sym.ne(self.st(c), Ic)))
        if n.memory:
            resume = AND(g, sym.eq(st0, Rc), sym.ne(self.mem(i), "-1"))
            start = self.G(ITE(resume, self.mem(i), "0"), i, "start")
            self.set_mem(i, "0", AND(g, NOT(fresh), NOT(resume)))
        else:
            start = "0"
        exits: list[tuple[int, str]] = []  # (k, guard that child k stopped the loop)
        reach = FALSE
        for k, c in enumerate(ch):
            reach = self.G(OR(reach, AND(g, sym.eq(start, str(k)))), i, "reach")
            self.tick(c, reach)
            cs = self.st(c)
            ex = self.G(AND(reach, sym.ne(cs, Sc)), i, "exit")
            if ex != FALSE:
                exits.append((k, ex))
            ok = AND(reach, sym.eq(cs, Sc))
            if k + 1 < len(ch):
                self.set_mem(i, str(k + 1), ok)
            reach = self.G(ok, i, "reach")
            if reach == FALSE and not n.memory:
                break
        if not n.memory:
            for j, c in enumerate(ch):
                stop_g = OR(*(ex for k, ex in exits if k < j))
                self.stop(c, INV, AND(stop_g, sym.ne(self.st(c), Ic)))
        # the child's status ends the sequence: failure stops it, running leaves it running
        for k, ex in exits:
            c = ch[k]
            cs = self.ret[c]  # the child's status right after its own tick
            self.stop(i, self.status_const[F], AND(ex, sym.eq(cs, self.status_const[F])))
            self.set_st(i, Rc, AND(ex, sym.eq(cs, Rc)))
        self.stop(i, S, reach)

    def tick_selector(self, inf: _NodeInfo, g: str) -> None:
        sym = self.sym
        n, i, ch = inf.node, inf.index, inf.children
        Rc, Sc, Fc, Ic = (self.status_const[x] for x in (R, S, F, INV))
        st0 = self.st(i)
        if not ch:
            self.set_mem(i, "-1", g)
            self.stop(i, F, g)
            return
        self.set_mem(i, "0", AND(g, sym.ne(st0, Rc)))
        if n.memory:
            index = self.G(self.mem(i), i, "start")
            for j, c in enumerate(ch):
                self.stop(c, INV, AND(g, f"({index} > {j})", sym.ne(self.st(c), Ic)))
        else:
            index = "0"
        previous = self.G(self.mem(i), i, "previous")
        reach = FALSE
        exits: list[tuple[int, str]] = []
        for k, c in enumerate(ch):
            reach = self.G(OR(reach, AND(g, sym.eq(index, str(k)))), i, "reach")
            self.tick(c, reach)
            cs = self.st(c)
            ex = self.G(AND(reach, OR(sym.eq(cs, Rc), sym.eq(cs, Sc))), i, "exit")
            if ex != FALSE:
                exits.append((k, ex))
            self.set_mem(i, str(k), ex)
            reach = self.G(AND(reach, NOT(ex)), i, "reach")
        # a new current child stops the children after it (lower priorities)
        for j, c in enumerate(ch):
            stop_g = OR(*(AND(ex, sym.ne(previous, str(k))) for k, ex in exits if k < j))
            self.stop(c, INV, AND(stop_g, sym.ne(self.st(c), Ic)))
        for k, ex in exits:
            cs = self.ret[ch[k]]  # the child's status right after its own tick
            self.stop(i, S, AND(ex, sym.eq(cs, Sc)))
            self.set_st(i, Rc, AND(ex, sym.eq(cs, Rc)))
        self.stop(i, F, reach)
        self.set_mem(i, str(len(ch) - 1), reach)

    def tick_parallel(self, inf: _NodeInfo, g: str) -> None:
        sym = self.sym
        n, i, ch = inf.node, inf.index, inf.children
        Rc, Sc, Fc, Ic = (self.status_const[x] for x in (R, S, F, INV))
        st0 = self.st(i)
        fresh = self.G(AND(g, sym.ne(st0, Rc)), i, "fresh")
        for c in ch:
            self.stop(c, INV, AND(fresh, sym.ne(self.st(c), Ic)))
        if not ch:
            self.stop(i, S, g)
            return
        for c in ch:
            gc = AND(g, sym.ne(self.st(c), Sc)) if n.synchronise else g
            self.tick(c, self.G(gc, c, "go"))
        any_f = OR(*(sym.eq(self.st(c), Fc) for c in ch))
        if n.policy is ParallelPolicy.SUCCESS_ON_ALL:
            succ = AND(*(sym.eq(self.st(c), Sc) for c in ch))
        elif n.policy is ParallelPolicy.SUCCESS_ON_ONE:
            succ = OR(*(sym.eq(self.st(c), Sc) for c in ch))
        else:
            by_name = {self.info[c].node.name: c for c in ch}
            succ = AND(*(sym.eq(self.st(by_name[s]), Sc) for s in n.selected))
        new = self.G(CASE([(any_f, Fc), (succ, Sc)], Rc), i, "new")
        for s in (S, F):
            self.stop(i, self.status_const[s], AND(g, sym.eq(new, self.status_const[s])))
        self.set_st(i, new, g)

    def tick_decorator(self, inf: _NodeInfo, g: str) -> None:
        sym = self.sym
        n, i = inf.node, inf.index
        c = inf.children[0]
        Rc, Sc, Fc, Ic = (self.status_const[x] for x in (R, S, F, INV))
        if n.kind is DecoratorKind.ONE_SHOT:
            fin = self.mem(i)
            bounce = self.G(AND(g, sym.ne(fin, Ic)), i, "bounce")
            for s in (S, F):
                self.stop(i, self.status_const[s], AND(bounce, sym.eq(fin, self.status_const[s])))
            self.set_st(i, fin, bounce)
            g = self.G(AND(g, NOT(bounce)), i, "go")
            if g == FALSE:
                return
        if n.kind.takes_count:
            self.set_mem(i, "0", AND(g, sym.ne(self.st(i), Rc)))
        self.tick(c, g)
        cs = self.st(c)
        new = self.update_decorator(inf, cs, g)
        new = self.G(new, i, "new")
        for s in (S, F):
            self.stop(i, self.status_const[s], AND(g, sym.eq(new, self.status_const[s])))
        self.set_st(i, new, g)

    def update_decorator(self, inf: _NodeInfo, cs: str, g: str) -> str:
        sym = self.sym
        n, i = inf.node, inf.index
        Rc, Sc, Fc = (self.status_const[x] for x in (R, S, F))
        remap = STATUS_REMAP.get(n.kind)
        if remap is not None:
            return CASE([(sym.eq(cs, self.status_const[a]), self.status_const[b])
                         for a, b in remap.items()], cs)
        count = n.count_value
        inc = lambda: ITE(f"({self.mem(i)} < {count})", f"({self.mem(i)} + 1)", self.mem(i))  # noqa: E731
        if n.kind is DecoratorKind.REPEAT:
            is_s = AND(g, sym.eq(cs, Sc))
            self.set_mem(i, inc(), is_s)
            return CASE([(sym.eq(cs, Fc), Fc),
                         (sym.eq(cs, Sc), ITE(sym.eq(self.mem(i), str(count)), Sc, Rc))], Rc)
        if n.kind is DecoratorKind.RETRY:
            is_f = AND(g, sym.eq(cs, Fc))
            self.set_mem(i, inc(), is_f)
            return CASE([(sym.eq(cs, Fc), ITE(f"({self.mem(i)} < {count})", Rc, Fc)),
                         (sym.eq(cs, Rc), Rc)], Sc)
        if n.kind is DecoratorKind.TIMEOUT:
            self.set_mem(i, inc(), g)
            late = self.G(AND(g, sym.eq(cs, Rc), f"({self.mem(i)} >= {count})"), i, "late")
            self.stop(inf.children[0], INV, late)
            return ITE(late, Fc, cs)
        return cs  # one_shot without a final status passes the child's status through

    # ---- the whole model ----
    def translate(self) -> SmvModel:
        m = self.m
        sym = self.sym
        Ic = self.status_const[INV]
        self.go: dict[int, str] = {}
        self.ret: dict[int, str] = {}
        self.declare()
        # `translate` first models faults, then translates again without `rt_err` when no
        # statement turned out able to fault
        may_fault = self.faults
        root_guard = NOT(self.rt_err) if may_fault else TRUE
        # the environment is sensed first; the tree reads the sensed values
        env_final = self.env_update(root_guard)
        self.env_next = {v.name: f"next({self.env_name[v.name]})" for v in m.environment.vars}
        for v in m.blackboard:
            sym.cells[("bb", v.name)] = self.bb_name[v.name]
        for (path, local), name in self.local_name.items():
            sym.cells[("loc", path, local)] = name
        for inf in self.info:
            mode = self.pt_mode[inf.index]
            if mode in ("full", "parallel"):
                sym.cells[("st", inf.index)] = self.pt_name[inf.path]
            elif mode == "running":
                # not RUNNING: py_trees' stale status is read by nobody, INVALID stands for it
                sym.cells[("st", inf.index)] = sym.define(
                    ITE(self.pt_name[inf.path], self.status_const[R], self.status_const[INV]),
                    f"was_{inf.short}")
            else:
                sym.cells[("st", inf.index)] = self.status_const[INV]
            if inf.index in self.child_name:
                sym.cells[("mem", inf.index)] = self.child_name[inf.index]
            elif inf.index in self.counter_name:
                sym.cells[("mem", inf.index)] = self.counter_name[inf.index]
            elif inf.index in self.final_name:
                sym.cells[("mem", inf.index)] = self.final_name[inf.index]
            elif inf.index in self.local_memory:
                sym.cells[("mem", inf.index)] = self.local_memory[inf.index]
        self.tick(0, root_guard)
        # the statuses of this tick
        status_defines = []
        for inf in self.info:
            g = self.go.get(inf.index, FALSE)
            ret = self.ret.get(inf.index, Ic)
            sym.comment("") if inf.index else sym.comment("the status of every node in this tick")
            d = sym.define(ITE(g, ret, Ic), f"status_{inf.short}", share=False)
            status_defines.append((inf.path, d))
        faults_env = sym.define(OR(*self.faults_env), "fault_env") if self.faults_env else FALSE
        faults_tree = sym.define(OR(*self.faults_tree), "fault_tick") if self.faults_tree else FALSE
        assume_next = TRUE
        if may_fault and m.environment.assumes and faults_tree != FALSE:
            read_next = lambda e: self.env_next[e.name]  # noqa: E731
            assume_next = sym.define(AND(*(self.expr(a.expr, read_next, [], TRUE)
                                           for a in m.environment.assumes)), "assume_next")
        fault_now = OR(faults_env, AND(assume_next, faults_tree))
        self.fault_sites = fault_now != FALSE
        # ---- ASSIGN ----
        inits: list[tuple[str, str]] = []
        nexts: list[tuple[str, str, str]] = []  # (var, expr, comment)
        for v in (*m.blackboard, *m.environment.vars):
            self.init_of(v, self.bb_name.get(v.name) or self.env_name[v.name], inits)
        for inf in self.info:
            n = inf.node
            if isinstance(n, Leaf) and n.kind is LeafKind.ACTION:
                for v in m.action_defs[n.definition].locals:
                    self.init_of(v, self.local_name[(inf.path, v.name)], inits)
        for v in m.blackboard:
            nexts.append((self.bb_name[v.name], sym.get(("bb", v.name)), ""))
        for v in m.environment.vars:
            name = self.env_name[v.name]
            if env_final[v.name] != f"next({name})":
                nexts.append((name, env_final[v.name], ""))
        for (path, local), name in self.local_name.items():
            nexts.append((name, sym.get(("loc", path, local)), ""))
        Rc = self.status_const[R]
        for inf in self.info:
            i = inf.index
            mode = self.pt_mode[i]
            if mode == "full":
                inits.append((self.pt_name[inf.path], Ic))
                nexts.append((self.pt_name[inf.path], self.st(i), ""))
            elif mode == "parallel":
                inits.append((self.pt_name[inf.path], Ic))
                nexts.append((self.pt_name[inf.path], ITE(sym.eq(self.st(self.parent[i]), Rc), self.st(i), Ic), ""))
            elif mode == "running":
                inits.append((self.pt_name[inf.path], FALSE))
                nexts.append((self.pt_name[inf.path], sym.eq(self.st(i), Rc), ""))
            final_st = self.st(i)
            if i in self.child_name:
                inits.append((self.child_name[i], "-1"))
                n = inf.node
                keep = sym.eq(final_st, Rc)
                nexts.append((self.child_name[i], ITE(keep, self.mem(i), "-1"), ""))
            elif i in self.counter_name:
                inits.append((self.counter_name[i], "0"))
                nexts.append((self.counter_name[i], ITE(sym.eq(final_st, Rc), self.mem(i), "0"), ""))
            elif i in self.final_name:
                inits.append((self.final_name[i], Ic))
                nexts.append((self.final_name[i], self.mem(i), ""))
        status_by_path = dict(status_defines)
        for p, name in self.obs_name.items():
            inits.append((name, Ic))
            nxt = status_by_path[p]
            if may_fault:
                nxt = ITE(self.rt_err, name, nxt)
            nexts.append((name, nxt, ""))
        inits.append((self.started, FALSE))
        nexts.append((self.started, TRUE, ""))
        if may_fault:
            inits.append((self.rt_err, FALSE))
            nexts.append((self.rt_err, OR(self.rt_err, fault_now), ""))
        # ---- constraints ----
        spec_read = self.spec_reader()
        invars = []
        for a in m.environment.assumes:
            text = self.expr(a.expr, spec_read, [], TRUE)
            invars.append((OR(self.rt_err, text) if may_fault else text, f"assume {a.name}"))
        trans = []
        if may_fault:
            free = [self.env_name[v.name] for v in m.environment.vars
                    if env_final[v.name] == f"next({self.env_name[v.name]})"]
            if free:
                trans.append((f"{self.rt_err} -> " + AND(*(f"(next({x}) = {x})" for x in free)),
                              "a faulting state is absorbing: the free inputs stay too"))
        justice = [(self.expr(f.expr, spec_read, [], TRUE), f"fair {f.name}")
                   for f in m.environment.fairs]
        if may_fault:
            justice.append((NOT(self.rt_err), "runs that fault are not runs of the mission"))
        specs_view, specs = self.specs(spec_read, may_fault)
        text = self.render(inits, nexts, invars, trans, justice, specs_view, status_defines, may_fault)
        name = ascii_identifier(m.name or "mission") + ".smv"
        return SmvModel(text, name, tuple(self.vars), tuple(specs), may_fault,
                        tuple((p, n) for p, n in self.obs_name.items()), tuple(status_defines),
                        self.variable_order(),
                        tuple((inf.path, self.pt_mode[inf.index]) for inf in self.info))

    def variable_order(self) -> tuple[str, ...]:
        """Variables in the order a tick reads them: the environment and its choices, the
        blackboard, then node by node in pre-order (its memory, status, locals and choices).
        BDDs of the transition relation stay small in this order; NuSMV's default (inputs
        first) can blow up exponentially on chains of choices."""
        rank = {VarKind.PT_STATUS: 0, VarKind.PT_RUNNING: 0, VarKind.CHILD: 1, VarKind.COUNTER: 1, VarKind.FINAL: 1,
                VarKind.STATUS: 2, VarKind.LOCAL: 3, VarKind.CHOICE: 4}

        def key(k_v):
            k, v = k_v
            if v.kind in (VarKind.STARTED, VarKind.FAULT):
                return (0, 0, 0, k)
            if v.kind is VarKind.ENVIRONMENT:
                return (1, 0, 0, k)
            if v.kind is VarKind.ENV_CHOICE:
                return (2, 0, 0, k)
            if v.kind is VarKind.BLACKBOARD:
                return (3, 0, 0, k)
            path = v.name.rpartition(".")[0] if v.kind is VarKind.LOCAL else v.name
            return (4, self.index[path], rank[v.kind], k)

        return tuple(v.smv for _, v in sorted(enumerate(self.vars), key=key))

    def init_of(self, v: VarDecl, name: str, inits: list) -> None:
        c = v.init
        t = v.type
        if c is None or isinstance(c, AnyValue):
            return
        if isinstance(c, Exactly):
            inits.append((name, self.const_text(c.expr, t)))
        elif isinstance(c, OneOf):
            vals = list(dict.fromkeys(self.const_text(e, t) for e in c.items))
            inits.append((name, "{" + ", ".join(vals) + "}" if len(vals) > 1 else vals[0]))
        elif isinstance(c, InRange):
            lo, hi = int(self.const_text(c.lo, t)), int(self.const_text(c.hi, t))
            vals = [str(x) for x in range(lo, hi + 1)]
            inits.append((name, "{" + ", ".join(vals) + "}" if len(vals) > 1 else vals[0]))

    def const_text(self, e: Expr, t: Type | None) -> str:
        from bt_dsl.model.evaluate import ConstFrame, evaluate

        return self.lit(evaluate(e, ConstFrame()), t)

    def declare(self) -> None:
        m = self.m
        for v in m.blackboard:
            self.add_var(SmvVar(self.bb_name[v.name], VarKind.BLACKBOARD, v.name, v.type,
                                decode=self.decode_for(v.type)),
                         self.type_text(v.type), f"blackboard {v.name}")
        for v in m.environment.vars:
            self.add_var(SmvVar(self.env_name[v.name], VarKind.ENVIRONMENT, v.name, v.type,
                                decode=self.decode_for(v.type)),
                         self.type_text(v.type), f"environment {v.name}")
        for inf in self.info:
            n = inf.node
            if isinstance(n, Leaf) and n.kind is LeafKind.ACTION:
                for v in m.action_defs[n.definition].locals:
                    key = f"{inf.path}.{v.name}"
                    self.add_var(SmvVar(self.local_name[(inf.path, v.name)], VarKind.LOCAL, key, v.type,
                                        decode=self.decode_for(v.type)),
                                 self.type_text(v.type), f"local {key}")
        sd = self.status_decode()
        for p, name in self.obs_name.items():
            self.add_var(SmvVar(name, VarKind.STATUS, p, None, decode=sd), self.status_type(),
                         f"status of {p} in this tick")
        for inf in self.info:
            i = inf.index
            if self.pt_mode[i] in ("full", "parallel"):
                self.add_var(SmvVar(self.pt_name[inf.path], VarKind.PT_STATUS, inf.path, None, decode=sd),
                             self.status_type(), f"py_trees status of {inf.path}")
            elif self.pt_mode[i] == "running":
                self.add_var(SmvVar(self.pt_name[inf.path], VarKind.PT_RUNNING, inf.path, BoolType()),
                             "boolean", f"py_trees status of {inf.path} is RUNNING")
            if i in self.child_name:
                k = len(inf.children)
                self.add_var(SmvVar(self.child_name[i], VarKind.CHILD, inf.path, IntType(-1, k - 1)),
                             f"-1..{max(k - 1, 0)}", f"current child of {inf.path} (-1: none)")
            elif i in self.counter_name:
                cnt = inf.node.count_value
                self.add_var(SmvVar(self.counter_name[i], VarKind.COUNTER, inf.path, IntType(0, cnt)),
                             f"0..{cnt}", f"{inf.node.kind.value} counter of {inf.path}")
            elif i in self.final_name:
                self.add_var(SmvVar(self.final_name[i], VarKind.FINAL, inf.path, None, decode=sd),
                             self.status_type((INV, S, F)), f"final status of {inf.path} (invalid: none yet)")
        self.add_var(SmvVar(self.started, VarKind.STARTED, "", BoolType()), "boolean",
                     "FALSE in the initial state only")
        if self.faults:
            self.add_var(SmvVar(self.rt_err, VarKind.FAULT, "", BoolType()), "boolean",
                         "a tick faulted (range, division by zero, empty choice)")

    def spec_reader(self) -> Callable[[Expr], str]:
        def read(e: Expr) -> str:
            if isinstance(e, VarRef) and e.scope is Scope.BLACKBOARD:
                return self.bb_name[e.name]
            if isinstance(e, VarRef) and e.scope is Scope.ENVIRONMENT:
                return self.env_name[e.name]
            if isinstance(e, NodeRef):
                s = self.obs_name[e.path]
                if e.attr is NodeAttr.STATUS:
                    return s
                if e.attr is NodeAttr.ACTIVE:
                    return f"({s} != {self.status_const[INV]})"
                return f"({s} = {self.status_const[Status(e.attr.value)]})"
            raise ValueError(f"a spec cannot read {e}")
        return read

    def temporal(self, e: Expr, read) -> str:
        if not isinstance(e, (Temporal, Unary, Binary)) or not any(isinstance(x, Temporal) for x in walk(e)):
            return self.expr(e, read, [], TRUE)
        t = lambda a: self.temporal(a, read)  # noqa: E731
        if isinstance(e, Unary):
            return NOT(t(e.arg))
        if isinstance(e, Binary):
            word = {BinOp.AND: "&", BinOp.OR: "|", BinOp.IMPLIES: "->", BinOp.IFF: "<->",
                    BinOp.EQ: "<->", BinOp.NE: "xor"}.get(e.op)
            if word is None:  # pragma: no cover - the type checker allows only boolean operators
                raise ValueError(f"operator {e.op.value} over temporal formulas")
            return f"({_paren(t(e.left))} {word} {_paren(t(e.right))})"
        op = e.op
        a = [t(x) for x in e.args]
        if op in (TemporalOp.AU, TemporalOp.EU):
            return f"{op.value[0]} [ {a[0]} U {a[1]} ]"
        if op is TemporalOp.U:
            return f"({_paren(a[0])} U {_paren(a[1])})"
        if op is TemporalOp.R:
            return f"({_paren(a[0])} V {_paren(a[1])})"
        if op is TemporalOp.W:
            return f"(({_paren(a[0])} U {_paren(a[1])}) | (G {_paren(a[0])}))"
        return f"({op.value} {_paren(a[0])})"

    def specs(self, read, may_fault: bool) -> tuple[list, list[SmvSpec]]:
        view, out = [], []
        src = self.m.source
        for s in self.m.specs:
            name = self.spec_name[s.name]
            loc = f"{src}:{s.span.line}"
            if s.kind is SpecKind.INVARIANT:
                body = self.expr(s.formula, read, [], TRUE)
                pre = [] if s.initially else [self.started]
                if may_fault:
                    pre.append(NOT(self.rt_err))
                text = f"{_paren(AND(*pre))} -> {_paren(body)}" if pre else body
                word = "INVARSPEC"
            elif s.kind is SpecKind.LTL:
                text, word = self.temporal(s.formula, read), "LTLSPEC"
            else:
                text, word = self.temporal(s.formula, read), "CTLSPEC"
            init = " initially" if s.initially else ""
            view.append({"comment": f"{s.kind.value}{init} {s.name} ({loc})", "word": word,
                         "name": name, "text": text})
            out.append(SmvSpec(s.name, s.kind.value, name, loc, s.initially))
        text = NOT(self.rt_err) if may_fault else TRUE
        why = "no tick faults" if may_fault else "no statement can fault (checked statically)"
        view.append({"comment": f"built-in range_ok: {why}", "word": "INVARSPEC",
                     "name": self.range_ok, "text": text})
        out.append(SmvSpec("range_ok", "invariant", self.range_ok, f"{src}:1", True, True))
        return view, out

    def render(self, inits, nexts, invars, trans, justice, specs_view, status_defines, may_fault) -> str:
        m = self.m
        stem = ascii_identifier(m.name or "mission")
        head = [*header_lines(m.source, "smv", m.overridden_consts),
                "One transition is one tick; state k is observed after tick k (state 0: before",
                "the first tick, every status invalid). See the backend's docstring for the encoding.",
                f"Check it with a good BDD variable order: NuSMV -i {stem}.ord {stem}.smv"]
        vmap = [f"{v.kind.value:<16} {v.name or '-':<40} {v.smv}" for v in self.vars
                if v.kind not in (VarKind.PT_STATUS, VarKind.PT_RUNNING, VarKind.CHILD, VarKind.COUNTER,
                                  VarKind.FINAL)
                and (may_fault or v.kind is not VarKind.FAULT)]
        mem_map = [f"{v.kind.value:<16} {v.name:<40} {v.smv}" for v in self.vars
                   if v.kind in (VarKind.PT_STATUS, VarKind.PT_RUNNING, VarKind.CHILD, VarKind.COUNTER,
                                 VarKind.FINAL)]
        smap = [f"{p:<56} {d}" for p, d in status_defines]
        defines = []
        for k, (name, text) in enumerate(self.sym.defines):
            c = self.sym.comments.get(k, "")
            defines.append({"name": name, "text": text, "comment": c})
        constants = list(dict.fromkeys(self.const_names()))
        return render("smv/model.smv.j2", header=head, constants=constants, var_map=vmap, memory_map=mem_map,
                      status_map=smap, vars=self.var_lines, ivars=self.ivar_lines,
                      defines=defines, inits=inits, nexts=nexts, invars=invars, trans=trans,
                      justice=justice, specs=specs_view)


class _StmtCtx:
    """What statement translation needs to know about its owner (a leaf or the environment)."""

    def __init__(self, tr: _Translator, owner: str, read, faults: list[str], cell, target_type):
        self.tr = tr
        self.owner = owner
        self.read = read
        self.faults = faults
        self.cell = cell
        self.target_type = target_type
        self.done = ("done", owner)
        self.result = ("result", owner)

    def choice_var(self, label: str, t: Type | None, statuses, domain: list[str] | None = None) -> str:
        tr = self.tr
        key = ("choice", self.owner, label)
        if key in tr.namer.names:
            return tr.namer.names[key]
        if self.owner == ENVIRONMENT:
            base, kind = f"env__{label}", VarKind.ENV_CHOICE
        else:
            base, kind = f"{tr.info[tr.index[self.owner]].short}__{label}", VarKind.CHOICE
        name = smv_name(tr.namer, key, base)
        if statuses is not None:
            type_text = tr.status_type(statuses)
            decode = tr.status_decode()
        elif domain is not None:
            # a boolean choice has both values (a single option is no choice at all)
            type_text = "boolean" if set(domain) == {TRUE, FALSE} else "{" + ", ".join(domain) + "}"
            decode = tr.decode_for(t)
        else:
            type_text = tr.type_text(t)  # type: ignore[arg-type]
            decode = tr.decode_for(t)
        what = "environment update" if self.owner == ENVIRONMENT else self.owner
        tr.add_var(SmvVar(name, kind, self.owner, t, label=label, decode=decode), type_text,
                   f"choice '{label}' of {what}", ivar=True)
        return name


def _statuses(m: Mission, n) -> frozenset[Status]:
    """The statuses node `n` may return when ticked (an over-approximation)."""
    if isinstance(n, Leaf):
        if n.kind is LeafKind.CHECK:
            return frozenset({S, F})
        return frozenset(st for s in _walk(m.action_defs[n.definition].body)
                         if isinstance(s, Return) for st in s.statuses)
    if isinstance(n, Decorator):
        child = _statuses(m, n.child)
        remap = STATUS_REMAP.get(n.kind)
        if remap is not None:
            return frozenset(remap.get(x, x) for x in child)
        many = n.count_value > 1
        if n.kind is DecoratorKind.REPEAT:
            return frozenset((child & {F, R}) | ({S} if S in child else set())
                             | ({R} if S in child and many else set()))
        if n.kind is DecoratorKind.RETRY:
            return frozenset((child & {S, R}) | ({F} if F in child else set())
                             | ({R} if F in child and many else set()))
        if n.kind is DecoratorKind.TIMEOUT:
            return child | ({F} if R in child else frozenset())
        return child  # one_shot: the child's status, or the final one (success or failure)
    kids = [_statuses(m, c) for c in n.children]
    if isinstance(n, Parallel):
        out = {S} | (({F} if any(F in k for k in kids) else set()))
        if any(R in k for k in kids):
            out.add(R)
        return frozenset(out)
    if not kids:
        return frozenset({S} if n.kind is CompositeKind.SEQUENCE else {F})
    return frozenset(set().union(*kids))


def _widen_all(types) -> Type | None:
    out = None
    for t in types:
        if isinstance(t, IntType):
            out = t if not isinstance(out, IntType) else IntType(min(out.lo, t.lo), max(out.hi, t.hi))
        elif out is None:
            out = t
    return out


def _walk(stmts):
    for s in stmts:
        yield s
        if isinstance(s, If):
            for _, body in s.branches:
                yield from _walk(body)
            yield from _walk(s.orelse)


def translate(mission: Mission, options: EmitOptions | None = None) -> SmvModel:
    """The SMV text of `mission` and its symbol table."""
    options = options or EmitOptions(source_name=mission.source)
    tr = _Translator(mission, options, faults=True)
    model = tr.translate()
    if not tr.fault_sites:
        model = _Translator(mission, options, faults=False).translate()
    return model


def emit(mission: Mission, options: EmitOptions | None = None) -> dict[str, str]:
    """`{"<mission>.smv": model, "<mission>.ord": BDD variable order}` (run `NuSMV -i
    <mission>.ord <mission>.smv`); `options.extra["observe"] = "all"` declares an observed
    status variable for every node (default: only the nodes specs and `fair` read)."""
    model = translate(mission, options)
    return {model.file_name: model.text, model.order_file_name: model.order_text}
