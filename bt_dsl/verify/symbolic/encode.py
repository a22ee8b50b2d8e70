"""A mission as a symbolic transition system: state variables, init, one tick as `trans`.

`SymbolicMission(m, encoding, observe)` builds, in its own pysmt `Environment`:

- **state variables** (`StateVar`, a current and a next symbol each): the environment, the
  blackboard, every action instance's locals, and what py_trees keeps between ticks --
  every node's internal status, the current child of selectors and of sequences with
  memory (`-1` for the interpreter's None), the counters of `repeat` / `retry` / `timeout`,
  the final status of `one_shot` (the code of `invalid` for None) -- then the *observed*
  status of the nodes that specs or `fair` constraints read (every node with
  `observe="all"`), the halted flags (only with `observe="all"`) and `started` (false only
  in state 0). Memory is normalised exactly as the interpreter's `TickRun.freeze`.
- **init**: the declared initial values (nondeterministic ones free within their domain),
  every status `invalid`, the assumes on the initial environment.
- **trans**: one whole tick as a formula over current state, this step's inputs and next
  state: *sense* (free environment inputs, the `update` block run in order), *tick* (the
  interpreter's `TickRun` executed symbolically: every statement and every py_trees
  `tick()`/`stop()` runs under a guard, the condition that this code runs, and each write
  is staged as `ite(guard, new, old)`, so a later node reads the earlier writes of the same
  tick), *observe* (the observed statuses). Nondeterministic points are input variables,
  one per choice point and step (`ChoicePoint`); a choice is constrained to its options
  only when it runs.
- **faults** (`FaultPoint`): every place a tick can fault (a value outside a declared
  range, `div`/`mod` by zero, an empty `lo..hi`), each with the condition that it is the
  *first* fault of the tick. `fault` (any fault in this step) is the built-in `range_ok`'s
  bad condition; a faulting tick is not a transition (`trans` excludes it), exactly as the
  interpreter's error successors have no state.
- **deadlock**: `env_ok` says that some sensing outcome exists (a faulting one or one the
  assumes allow); a state with no such input has no successor.

`predicate(expr)` compiles a state predicate (an invariant, an LTL atom, a fair
constraint) over the current state; node references read the observed statuses.
`decode_state` turns model values back into an interpreter `State` (with
`observe="all"`). The tests compare `trans` with `bt_dsl.interp.successors` state by state.
"""

from __future__ import annotations

import enum
import weakref
from dataclasses import dataclass
from typing import Any, Callable

from pysmt.environment import Environment
from pysmt.fnode import FNode

from bt_dsl.interp.engine import initial_memory
from bt_dsl.interp.faults import ENVIRONMENT, FaultKind
from bt_dsl.interp.layout import Kind, Layout, NodeInfo, layout
from bt_dsl.interp.state import State
from bt_dsl.interp.valuations import init_domain, is_choice
from bt_dsl.model import (
    AnyValue,
    Assign,
    BinOp,
    Binary,
    BoolLit,
    BoolType,
    Call,
    ConstRef,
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
    Mission,
    NodeAttr,
    NodeRef,
    OneOf,
    ParallelPolicy,
    ParamRef,
    Return,
    Scope,
    Status,
    StatusLit,
    StatusType,
    Temporal,
    Type,
    UnOp,
    Unary,
    VarRef,
    walk,
    walk_stmts,
)
from bt_dsl.model.tree import ONE_SHOT_ENDS, STATUS_REMAP
from bt_dsl.verify.symbolic.values import (
    N_STATUS,
    SORT_BOOL,
    SORT_NUM,
    SORT_STATUS,
    STATUS_CODES,
    STATUS_OF_CODE,
    BVCodec,
    Codec,
    Encoding,
    IntCodec,
    Sort,
    signed_width,
    small,
)

S, F, R, INV = (STATUS_CODES[s] for s in (Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID))
#: the memory value of a current child index that the interpreter keeps as None
NO_CHILD = -1
_REMAP = {k: {STATUS_CODES[a]: STATUS_CODES[b] for a, b in m.items()} for k, m in STATUS_REMAP.items()}
_ONE_SHOT_ENDS = {p: tuple(STATUS_CODES[s] for s in ends) for p, ends in ONE_SHOT_ENDS.items()}


class Unsupported(Exception):
    """A mission the symbolic encoding does not cover (the message says what)."""


class VarKind(enum.Enum):
    ENV = "env"
    BB = "bb"
    LOCAL = "local"
    STATUS = "status"
    MEMORY = "memory"
    OBSERVED = "observed"
    HALTED = "halted"
    STARTED = "started"


class Observe(enum.Enum):
    """Which observations are state: those the specs read, or everything (for tests)."""

    SPECS = "specs"
    ALL = "all"


@dataclass(frozen=True)
class StateVar:
    name: str
    kind: VarKind
    index: int  # variable index, local slot or node index
    sort: Sort
    domain: FNode  # over `cur`
    cur: FNode
    nxt: FNode
    mtype: Type | None = None  # the model type of a variable (for JSON values)


@dataclass(frozen=True)
class ChoicePoint:
    """A nondeterministic point of one step: leaf `node` (or `environment`) and `label`.
    `executed` holds when the point runs (and no fault happened before it)."""

    node: str
    label: str
    var: FNode
    sort: Sort
    executed: FNode
    mtype: Type | None = None  # None: a status choice (`return a | b`)


@dataclass(frozen=True)
class FaultPoint:
    """One place the tick can fault; `cond` holds when it is the tick's first fault."""

    kind: FaultKind
    node: str
    variable: str
    cond: FNode
    value: FNode | None = None
    #: for faults of the environment update: the environment at the fault (None where the
    #: interpreter reports None, i.e. the target of a non-range fault)
    env: tuple | None = None


@dataclass(frozen=True)
class InputVar:
    """A free environment input or a choice variable of the environment update, with the
    finite set of values it may usefully take (for expanding the deadlock check)."""

    var: FNode
    sort: Sort
    values: tuple


def _sort_of(t: Type | None) -> Sort:
    if isinstance(t, BoolType):
        return SORT_BOOL
    if isinstance(t, IntType):
        return SORT_NUM
    if isinstance(t, EnumType):
        return small(len(t.members))
    if isinstance(t, StatusType):
        return SORT_STATUS
    raise Unsupported(f"no symbolic sort for type {t}")


# ------------------------------------------------------------------ expressions


class _Frame:
    """Where an expression's names get their terms."""

    def __init__(self, var: Callable[[str, Scope], FNode], params: dict[str, Any] | None = None,
                 status: Callable[[str], FNode] | None = None, slots: dict[str, int] | None = None):
        self.var = var
        self.params = params or {}
        self.status = status
        self.slots = slots or {}  # a leaf's locals: name -> slot in the locals vector


class ExprCompiler:
    """Model expressions to terms: `ev(e, frame) -> (term, fault or None)`.

    The fault term says when evaluating `e` divides by zero; it follows the interpreter's
    evaluation order exactly (`and`, `or`, `->`, `ite` and `in` short-circuit there)."""

    def __init__(self, c: Codec):
        self.c = c

    def const_of(self, v: Any, t: Type | None) -> FNode:
        c = self.c
        if isinstance(t, BoolType) or isinstance(v, bool):
            return c.bool_const(bool(v))
        if isinstance(t, EnumType):
            return c.code(t.members.index(v), small(len(t.members)))
        if isinstance(t, StatusType) or isinstance(v, Status):
            return c.code(STATUS_CODES[v], SORT_STATUS)
        return c.num(int(v))

    def ev(self, e: Expr, fr: _Frame) -> tuple[FNode, FNode | None]:
        c = self.c
        match e:
            case BoolLit(value=v):
                return c.bool_const(v), None
            case IntLit(value=v):
                return c.num(v), None
            case StatusLit(value=v):
                return c.code(STATUS_CODES[v], SORT_STATUS), None
            case EnumLit(member=mem, type=t):
                return c.code(t.members.index(mem), small(len(t.members))), None
            case ConstRef(value=v, type=t):
                return self.const_of(v, t), None
            case VarRef(name=n, scope=s):
                return fr.var(n, s), None
            case ParamRef(name=n, type=t):
                return self.const_of(fr.params[n], t), None
            case NodeRef(path=p, attr=a):
                st = fr.status(p)  # type: ignore[misc]
                if a is NodeAttr.STATUS:
                    return st, None
                if a is NodeAttr.ACTIVE:
                    return c.not_(c.eq(st, c.code(INV, SORT_STATUS))), None
                code = {NodeAttr.SUCCESS: S, NodeAttr.FAILURE: F, NodeAttr.RUNNING: R}[a]
                return c.eq(st, c.code(code, SORT_STATUS)), None
            case Unary(op=UnOp.NOT, arg=a):
                x, f = self.ev(a, fr)
                return c.not_(x), f
            case Unary(op=UnOp.NEG, arg=a):
                x, f = self.ev(a, fr)
                return c.neg(x), f
            case Binary(op=op, left=left, right=right):
                return self._binary(op, left, right, fr)
            case Ite(cond=cond, then=t, other=o):
                x, fc = self.ev(cond, fr)
                a, fa = self.ev(t, fr)
                b, fb = self.ev(o, fr)
                return c.ite(x, a, b), _any(c, fc, _guard(c, x, fa), _guard(c, c.not_(x), fb))
            case InSet(elem=el, items=items):
                v, fe = self.ev(el, fr)
                hits, faults, before = [], [fe], c.TRUE
                for it in items:
                    x, fx = self.ev(it, fr)
                    faults.append(_guard(c, before, fx))
                    hit = c.eq(v, x)
                    hits.append(hit)
                    before = c.and_(before, c.not_(hit))
                return c.or_(*hits), _any(c, *faults)
            case Call(func=fn, args=args):
                vals, faults = [], []
                for a in args:
                    x, fx = self.ev(a, fr)
                    vals.append(x)
                    faults.append(fx)
                f = _any(c, *faults)
                if fn is Func.ABS:
                    return c.abs_(vals[0]), f
                if fn is Func.COUNT:
                    acc = c.num(0)
                    for x in vals:
                        acc = c.add(acc, c.ite(x, c.num(1), c.num(0)))
                    return acc, f
                acc = vals[0]
                for x in vals[1:]:
                    # min/max keep the first of equal values; equal values are equal terms
                    if fn is Func.MIN:
                        acc = c.ite(c.lt(x, acc), x, acc)
                    else:
                        acc = c.ite(c.lt(acc, x), x, acc)
                return acc, f
            case Temporal():
                raise Unsupported("temporal operators are not state predicates")
        raise Unsupported(f"cannot encode {type(e).__name__}")

    def _binary(self, op: BinOp, left: Expr, right: Expr, fr: _Frame):
        c = self.c
        a, fa = self.ev(left, fr)
        b, fb = self.ev(right, fr)
        if op is BinOp.AND:
            return c.and_(a, b), _any(c, fa, _guard(c, a, fb))
        if op is BinOp.OR:
            return c.or_(a, b), _any(c, fa, _guard(c, c.not_(a), fb))
        if op is BinOp.IMPLIES:
            return c.implies(a, b), _any(c, fa, _guard(c, a, fb))
        f = _any(c, fa, fb)
        if op in (BinOp.IFF, BinOp.EQ):
            return c.eq(a, b), f
        if op is BinOp.NE:
            return c.not_(c.eq(a, b)), f
        if op is BinOp.LT:
            return c.lt(a, b), f
        if op is BinOp.LE:
            return c.le(a, b), f
        if op is BinOp.GT:
            return c.lt(b, a), f
        if op is BinOp.GE:
            return c.le(b, a), f
        if op is BinOp.ADD:
            return c.add(a, b), f
        if op is BinOp.SUB:
            return c.sub(a, b), f
        if op is BinOp.MUL:
            return c.mul(a, b), f
        zero = c.eq(b, c.num(0))
        f = _any(c, f, zero)
        # the quotient of a division by zero is never used: the tick faults
        if op is BinOp.DIV:
            return c.tdiv(a, b), f
        return c.tmod(a, b), f


def _guard(c: Codec, g: FNode, f: FNode | None) -> FNode | None:
    return None if f is None else c.and_(g, f)


def _any(c: Codec, *fs: FNode | None) -> FNode | None:
    xs = [f for f in fs if f is not None]
    return c.or_(*xs) if xs else None


# ------------------------------------------------------------------ the mission


def _all_exprs(m: Mission):
    """Every expression of the mission (for the bit-width), in no particular order."""
    def from_stmts(stmts):
        for s in walk_stmts(stmts):
            if isinstance(s, Assign):
                yield from _choice_exprs(s.value)
            elif isinstance(s, If):
                for cond, _ in s.branches:
                    yield cond
    for v in (*m.blackboard, *m.environment.vars):
        if v.init is not None:
            yield from _choice_exprs(v.init)
    yield from from_stmts(m.environment.update)
    for a in m.environment.assumes:
        yield a.expr
    for f in m.environment.fairs:
        yield f.expr
    for ck in m.checks:
        yield ck.expr
    for a in m.actions:
        yield from from_stmts(a.body)
        yield from from_stmts(a.on_halt)
        for v in a.locals:
            if v.init is not None:
                yield from _choice_exprs(v.init)
    for s in m.specs:
        yield s.formula


def _choice_exprs(c):
    if isinstance(c, Exactly):
        yield c.expr
    elif isinstance(c, OneOf):
        yield from c.items
    elif isinstance(c, InRange):
        yield c.lo
        yield c.hi


def num_bounds(m: Mission, lay: Layout) -> tuple[int, int]:
    """Bounds of every integer value the encoding can compute (for the bit-vector width)."""
    lo, hi = -1, 1
    for e in _all_exprs(m):
        for x in walk(e):
            t = getattr(x, "type", None)
            if isinstance(t, IntType):
                lo, hi = min(lo, t.lo), max(hi, t.hi)
    for v in (*m.blackboard, *m.environment.vars, *(s.decl for s in lay.local_slots)):
        if isinstance(v.type, IntType):
            lo, hi = min(lo, v.type.lo), max(hi, v.type.hi)
    for n in lay.nodes:
        hi = max(hi, len(n.children) + 1, n.count + 1)
    return lo, hi


def referenced_paths(m: Mission) -> set[str]:
    """Nodes whose observed status a spec or a fair constraint reads."""
    out = set()
    exprs = [s.formula for s in m.specs] + [f.expr for f in m.environment.fairs]
    for e in exprs:
        for x in walk(e):
            if isinstance(x, NodeRef):
                out.add(x.path)
    return out


class SymbolicMission:
    """The symbolic transition system of one mission (see the module docstring)."""

    def __init__(self, m: Mission, encoding: Encoding | str = Encoding.BV,
                 observe: Observe | str = Observe.SPECS, extra_observed: tuple[str, ...] = ()):
        self.m = m
        self.encoding = Encoding(encoding)
        self.observe = Observe(observe)
        self.lay = lay = layout(m)
        self.env = Environment()
        if self.encoding is Encoding.BV:
            lo, hi = num_bounds(m, lay)
            # one margin bit: no intermediate value comes near the ends of the range
            self.c: Codec = BVCodec(self.env, signed_width(lo, hi) + 1)
        else:
            self.c = IntCodec(self.env)
        self.ex = ExprCompiler(self.c)
        if self.observe is Observe.ALL:
            self.observed_nodes = tuple(range(lay.n))
        else:
            refs = referenced_paths(m) | set(extra_observed)
            self.observed_nodes = tuple(i for i, p in enumerate(lay.paths) if p in refs)
        self.state_vars: list[StateVar] = []
        self._by_key: dict[tuple[VarKind, int], StateVar] = {}
        self._declare_state()
        self.choices: list[ChoicePoint] = []
        self.env_inputs: list[InputVar] = []
        self.inputs: list[FNode] = []
        self.faults: list[FaultPoint] = []
        self._build_init()
        _Step(self).build()

    # ---- state variables
    def _add(self, name: str, kind: VarKind, index: int, sort: Sort, domain: Callable[[FNode], FNode],
             mtype: Type | None = None) -> StateVar:
        cur = self.c.var(name, sort)
        nxt = self.c.var(name + "'", sort)
        sv = StateVar(name, kind, index, sort, domain(cur), cur, nxt, mtype)
        self.state_vars.append(sv)
        self._by_key[(kind, index)] = sv
        return sv

    def _type_domain(self, t: Type) -> Callable[[FNode], FNode]:
        c = self.c
        if isinstance(t, IntType):
            return lambda x: c.in_range(x, t.lo, t.hi)
        if isinstance(t, EnumType):
            return lambda x: c.code_domain(x, len(t.members), small(len(t.members)))
        return lambda x: c.TRUE

    def _declare_state(self) -> None:
        lay, c = self.lay, self.c
        for i, v in enumerate(lay.env_vars):
            self._add(f"env.{v.name}", VarKind.ENV, i, _sort_of(v.type), self._type_domain(v.type), v.type)
        for i, v in enumerate(lay.bb_vars):
            self._add(f"bb.{v.name}", VarKind.BB, i, _sort_of(v.type), self._type_domain(v.type), v.type)
        for i, s in enumerate(lay.local_slots):
            self._add(f"loc.{s.leaf}.{s.name}", VarKind.LOCAL, i, _sort_of(s.decl.type),
                      self._type_domain(s.decl.type), s.decl.type)

        def status_dom(x: FNode) -> FNode:
            return c.code_domain(x, N_STATUS, SORT_STATUS)

        for n in lay.nodes:
            self._add(f"st.{n.path}", VarKind.STATUS, n.index, SORT_STATUS, status_dom)
        for n in lay.nodes:
            kind = self.memory_kind(n)
            if kind == "index":
                k = len(n.children)
                self._add(f"mem.{n.path}", VarKind.MEMORY, n.index, SORT_NUM,
                          lambda x, k=k: c.in_range(x, NO_CHILD, k - 1))
            elif kind == "counter":
                self._add(f"mem.{n.path}", VarKind.MEMORY, n.index, SORT_NUM,
                          lambda x, k=n.count: c.in_range(x, 0, max(k - 1, 0)))
            elif kind == "final":
                self._add(f"mem.{n.path}", VarKind.MEMORY, n.index, SORT_STATUS,
                          lambda x: c.and_(status_dom(x), c.not_(c.eq(x, c.code(R, SORT_STATUS)))))
        for i in self.observed_nodes:
            self._add(f"obs.{lay.paths[i]}", VarKind.OBSERVED, i, SORT_STATUS, status_dom)
        if self.observe is Observe.ALL:
            for i in range(lay.n):
                self._add(f"halted.{lay.paths[i]}", VarKind.HALTED, i, SORT_BOOL, lambda x: c.TRUE)
        self.started = self._add("started", VarKind.STARTED, 0, SORT_BOOL, lambda x: c.TRUE)

    @staticmethod
    def memory_kind(n: NodeInfo) -> str | None:
        """What memory the interpreter keeps for node `n` across ticks (None: nothing)."""
        if n.kind is Kind.SELECTOR and n.children:
            return "index"
        if n.kind is Kind.SEQUENCE and n.memory and n.children:
            return "index"
        if n.kind is Kind.DECORATOR and n.decorator.takes_count:
            return "counter"
        if n.kind is Kind.DECORATOR and n.decorator is DecoratorKind.ONE_SHOT:
            return "final"
        return None

    def var(self, kind: VarKind, index: int) -> StateVar:
        return self._by_key[(kind, index)]

    def has(self, kind: VarKind, index: int) -> bool:
        return (kind, index) in self._by_key

    @property
    def domain(self) -> FNode:
        """Every state variable in its domain, and the memory normalised as the
        interpreter's: a current child or a counter is kept only while its node runs.
        (Both hold in every reachable state; induction starts from any such state.)"""
        c = self.c
        parts = [v.domain for v in self.state_vars]
        for sv in self.state_vars:
            if sv.kind is not VarKind.MEMORY:
                continue
            kind = self.memory_kind(self.lay.nodes[sv.index])
            if kind == "final":
                continue
            running = c.eq(self.var(VarKind.STATUS, sv.index).cur, c.code(R, SORT_STATUS))
            idle = c.num(NO_CHILD if kind == "index" else 0)
            parts.append(c.or_(running, c.eq(sv.cur, idle)))
            if kind == "index":
                parts.append(c.or_(c.not_(running), c.not_(c.eq(sv.cur, idle))))
        return c.and_(*parts)

    # ---- init
    def _build_init(self) -> None:
        c, lay = self.c, self.lay
        parts = []
        decls = [(VarKind.ENV, i, v) for i, v in enumerate(lay.env_vars)]
        decls += [(VarKind.BB, i, v) for i, v in enumerate(lay.bb_vars)]
        decls += [(VarKind.LOCAL, i, s.decl) for i, s in enumerate(lay.local_slots)]
        for kind, i, decl in decls:
            sv = self.var(kind, i)
            dom = init_domain(decl)
            if is_choice(decl) and len(dom) == len(decl.type.values()):  # type: ignore[union-attr]
                parts.append(sv.domain)
            elif isinstance(decl.type, IntType) and dom == tuple(range(min(dom), max(dom) + 1)):
                parts.append(c.in_range(sv.cur, min(dom), max(dom)))
            else:
                parts.append(c.or_(*(c.eq(sv.cur, self.ex.const_of(v, decl.type)) for v in dom)))
        mem0 = initial_memory(lay)
        for sv in self.state_vars:
            if sv.kind in (VarKind.STATUS, VarKind.OBSERVED):
                parts.append(c.eq(sv.cur, c.code(INV, SORT_STATUS)))
            elif sv.kind is VarKind.MEMORY:
                n = lay.nodes[sv.index]
                v = mem0[sv.index]
                if self.memory_kind(n) == "final":
                    parts.append(c.eq(sv.cur, c.code(INV, SORT_STATUS)))
                else:
                    parts.append(c.eq(sv.cur, c.num(NO_CHILD if v is None else v)))
            elif sv.kind in (VarKind.HALTED, VarKind.STARTED):
                parts.append(c.not_(sv.cur))
        env_frame = _Frame(lambda name, scope: self.var(VarKind.ENV, lay.env_index[name]).cur)
        for a in self.m.environment.assumes:
            parts.append(self.ex.ev(a.expr, env_frame)[0])
        self.init = c.and_(*parts)

    # ---- reading states
    def state_frame(self, use_next: bool = False) -> _Frame:
        lay = self.lay

        def var(name: str, scope: Scope) -> FNode:
            if scope is Scope.ENVIRONMENT:
                sv = self.var(VarKind.ENV, lay.env_index[name])
            elif scope is Scope.BLACKBOARD:
                sv = self.var(VarKind.BB, lay.bb_index[name])
            else:
                raise Unsupported(f"a local ('{name}') has no value outside its action")
            return sv.nxt if use_next else sv.cur

        def status(path: str) -> FNode:
            i = lay.index[path]
            if not self.has(VarKind.OBSERVED, i):
                raise Unsupported(f"node '{path}' is not observed by this encoding")
            sv = self.var(VarKind.OBSERVED, i)
            return sv.nxt if use_next else sv.cur

        return _Frame(var, status=status)

    def predicate(self, expr: Expr, use_next: bool = False) -> FNode:
        """The state predicate `expr` over the current (or next) state."""
        return self.ex.ev(expr, self.state_frame(use_next))[0]

    def json_value(self, v: int | bool, sort: Sort, mtype: Type | None) -> Any:
        """A model value (Python int/bool of a code) in the trace formats' JSON form."""
        if sort.kind == "bool":
            return bool(v)
        if isinstance(mtype, EnumType):
            return mtype.members[v]
        if sort == SORT_STATUS and mtype is None:
            return STATUS_OF_CODE[v].value
        return int(v)

    def model_value(self, sv: StateVar, v: int | bool) -> Any:
        """A state variable's model value as the interpreter keeps it."""
        if sv.kind in (VarKind.ENV, VarKind.BB, VarKind.LOCAL):
            return self.json_value(v, sv.sort, sv.mtype)
        if sv.kind in (VarKind.STATUS, VarKind.OBSERVED):
            return STATUS_OF_CODE[int(v)]
        if sv.kind is VarKind.MEMORY:
            kind = self.memory_kind(self.lay.nodes[sv.index])
            if kind == "final":
                return None if v == INV else STATUS_OF_CODE[int(v)]
            if kind == "index":
                return None if v == NO_CHILD else int(v)
            return int(v)
        return bool(v)

    def decode_state(self, values: dict[str, Any]) -> State:
        """The interpreter `State` of model values by state-variable name (`observe="all"`)."""
        if self.observe is not Observe.ALL:
            raise ValueError("decoding a whole interpreter state needs observe='all'")
        lay = self.lay
        get = {sv.name: self.model_value(sv, values[sv.name]) for sv in self.state_vars}
        env = tuple(get[f"env.{v.name}"] for v in lay.env_vars)
        bb = tuple(get[f"bb.{v.name}"] for v in lay.bb_vars)
        loc = tuple(get[f"loc.{s.leaf}.{s.name}"] for s in lay.local_slots)
        status = tuple(get[f"st.{p}"] for p in lay.paths)
        mem0 = initial_memory(lay)
        mem = tuple(get.get(f"mem.{p}", mem0[i]) for i, p in enumerate(lay.paths))
        obs = tuple(get[f"obs.{p}"] for p in lay.paths)
        halted = tuple(i for i, p in enumerate(lay.paths) if get[f"halted.{p}"])
        return State(env, bb, loc, status, mem, obs, halted)

    def encode_state(self, s: State) -> FNode:
        """The formula that pins the current state to interpreter state `s`."""
        lay, c = self.lay, self.c
        parts = []
        for sv in self.state_vars:
            if sv.kind is VarKind.ENV:
                v = s.env[sv.index]
            elif sv.kind is VarKind.BB:
                v = s.blackboard[sv.index]
            elif sv.kind is VarKind.LOCAL:
                v = s.locals[sv.index]
            elif sv.kind is VarKind.STATUS:
                v = s.status[sv.index]
            elif sv.kind is VarKind.OBSERVED:
                v = s.observed[sv.index]
            elif sv.kind is VarKind.HALTED:
                parts.append(sv.cur if sv.index in s.halted else c.not_(sv.cur))
                continue
            elif sv.kind is VarKind.STARTED:
                continue
            else:
                mv = s.memory[sv.index]
                kind = self.memory_kind(lay.nodes[sv.index])
                if kind == "final":
                    parts.append(c.eq(sv.cur, c.code(INV if mv is None else STATUS_CODES[mv], SORT_STATUS)))
                else:
                    parts.append(c.eq(sv.cur, c.num(NO_CHILD if mv is None else mv)))
                continue
            if sv.kind in (VarKind.STATUS, VarKind.OBSERVED):
                parts.append(c.eq(sv.cur, c.code(STATUS_CODES[v], SORT_STATUS)))
            else:
                parts.append(c.eq(sv.cur, self.ex.const_of(v, sv.mtype)))
        return c.and_(*parts)


# ------------------------------------------------------------------ one step


class _Step:
    """Builds `trans`, `fault`, `env_ok` and the choice points of one tick of `sm`."""

    def __init__(self, sm: SymbolicMission):
        self.sm = sm
        self.c = sm.c
        self.ex = sm.ex
        self.lay = sm.lay
        self.nodes = sm.lay.nodes
        self.ok = self.c.TRUE  # no fault so far in this tick
        self.fault_guard = self.c.TRUE  # assumes hold (set once the environment is sensed)
        self.input_ok: list[FNode] = []
        self.env_input_ok: list[FNode] = []
        self._in_env = False
        self._env_snapshot: list | None = None

    # ---- bookkeeping
    def fault(self, kind: FaultKind, node: str, variable: str, cond: FNode | None, g: FNode,
              value: FNode | None = None) -> None:
        c = self.c
        if cond is None:
            return
        hit = c.and_(g, cond)
        if hit is c.FALSE:
            return
        snap = None
        if self._in_env and self._env_snapshot is not None:
            snap = list(self._env_snapshot)
            if variable in self.lay.env_index:
                snap[self.lay.env_index[variable]] = value  # None unless a range fault
            snap = tuple(snap)
        self.sm.faults.append(FaultPoint(kind, node, variable, c.and_(self.ok, self.fault_guard, hit),
                                         value, snap))
        self.ok = c.and_(self.ok, c.not_(hit))

    def choice(self, node: str, label: str, sort: Sort, g: FNode, allowed: Callable[[FNode], FNode],
               mtype: Type | None, values: tuple = ()) -> FNode:
        c = self.c
        x = c.var(f"in.choice.{node}.{label}", sort)
        executed = c.and_(self.ok, g)
        self.sm.inputs.append(x)
        constraint = c.implies(executed, allowed(x))
        self.input_ok.append(constraint)
        if node == ENVIRONMENT:
            self.env_input_ok.append(constraint)
            self.sm.env_inputs.append(InputVar(x, sort, values))
        self.sm.choices.append(ChoicePoint(node, label, x, sort, executed, mtype))
        return x

    # ---- the whole step
    def build(self) -> None:
        sm, c, lay = self.sm, self.c, self.lay
        cur = {(sv.kind, sv.index): sv.cur for sv in sm.state_vars}
        # sense
        env = [cur[(VarKind.ENV, i)] for i in range(len(lay.env_vars))]
        for i in lay.free_env:
            v = lay.env_vars[i]
            x = c.var(f"in.free.{v.name}", _sort_of(v.type))
            sm.inputs.append(x)
            dom = sm._type_domain(v.type)(x)
            self.input_ok.append(dom)
            self.env_input_ok.append(dom)
            sm.env_inputs.append(InputVar(x, _sort_of(v.type), v.type.values()))  # type: ignore[union-attr]
            env[i] = x
        bb0 = [cur[(VarKind.BB, i)] for i in range(len(lay.bb_vars))]

        def env_var(name: str, scope: Scope) -> FNode:
            if scope is Scope.ENVIRONMENT:
                return env[lay.env_index[name]]
            return bb0[lay.bb_index[name]]

        def env_write(scope: Scope, name: str, v: FNode, g: FNode) -> None:
            i = lay.env_index[name]
            env[i] = c.ite(g, v, env[i])

        def env_type(scope: Scope, name: str) -> Type:
            return lay.env_vars[lay.env_index[name]].type  # type: ignore[return-value]

        self._in_env = True
        self._env_snapshot = env  # the live list: fault() copies it
        _Exec(self, ENVIRONMENT, _Frame(env_var), env_write, env_type).run(sm.m.environment.update, c.TRUE, [])
        self._in_env = False
        self._env_snapshot = None
        env_fault = c.not_(self.ok)
        sensed = tuple(env)
        fr = _Frame(lambda name, scope: sensed[lay.env_index[name]])
        assume_ok = c.and_(*(self.ex.ev(a.expr, fr)[0] for a in sm.m.environment.assumes))
        sm.sensed_env = sensed
        sm.env_ok = c.and_(*self.env_input_ok, c.or_(env_fault, assume_ok))
        sm.assume_ok = assume_ok
        # tick
        self.fault_guard = assume_ok
        self.env_now = sensed
        self.bb = list(bb0)
        self.loc = [cur[(VarKind.LOCAL, i)] for i in range(len(lay.local_slots))]
        self.st = [cur[(VarKind.STATUS, i)] for i in range(lay.n)]
        self.mem: list[FNode | None] = [cur.get((VarKind.MEMORY, i)) for i in range(lay.n)]
        self.obs = [c.code(INV, SORT_STATUS)] * lay.n
        self.halted = [c.FALSE] * lay.n
        if lay.n:
            self.tick(0, c.TRUE)
        # observe: next-state values, memory normalised as TickRun.freeze
        nxt: dict[tuple[VarKind, int], FNode] = {}
        for i in range(len(lay.env_vars)):
            nxt[(VarKind.ENV, i)] = sensed[i]
        for i in range(len(lay.bb_vars)):
            nxt[(VarKind.BB, i)] = self.bb[i]
        for i in range(len(lay.local_slots)):
            nxt[(VarKind.LOCAL, i)] = self.loc[i]
        for n in self.nodes:
            i = n.index
            nxt[(VarKind.STATUS, i)] = self.st[i]
            kind = sm.memory_kind(n)
            running = c.eq(self.st[i], self.code(R))
            if kind == "index":
                nxt[(VarKind.MEMORY, i)] = c.ite(running, self.mem[i], c.num(NO_CHILD))
            elif kind == "counter":
                nxt[(VarKind.MEMORY, i)] = c.ite(running, self.mem[i], c.num(0))
            elif kind == "final":
                nxt[(VarKind.MEMORY, i)] = self.mem[i]
            nxt[(VarKind.OBSERVED, i)] = self.obs[i]
            nxt[(VarKind.HALTED, i)] = self.halted[i]
        nxt[(VarKind.STARTED, 0)] = c.TRUE
        sm.next_value = {k: v for k, v in nxt.items() if sm.has(*k)}
        eqs = [c.eq(sv.nxt, nxt[(sv.kind, sv.index)]) for sv in sm.state_vars]
        sm.input_ok = c.and_(*self.input_ok)
        sm.no_fault = self.ok
        sm.fault = c.and_(sm.input_ok, c.or_(*(f.cond for f in sm.faults)))
        sm.trans = c.and_(sm.input_ok, assume_ok, self.ok, *eqs)

    # ---- helpers
    def code(self, s: int) -> FNode:
        return self.c.code(s, SORT_STATUS)

    def is_(self, t: FNode, s: int) -> FNode:
        return self.c.eq(t, self.code(s))

    def put_st(self, i: int, g: FNode, v: FNode) -> None:
        self.st[i] = self.c.ite(g, v, self.st[i])

    def put_obs(self, i: int, g: FNode, v: FNode) -> None:
        self.obs[i] = self.c.ite(g, v, self.obs[i])

    def put_mem(self, i: int, g: FNode, v: FNode) -> None:
        if self.mem[i] is not None:
            self.mem[i] = self.c.ite(g, v, self.mem[i])

    def halt(self, i: int, cond: FNode) -> None:
        self.halted[i] = self.c.or_(self.halted[i], cond)

    # ---- Behaviour.tick dispatch
    def tick(self, i: int, g: FNode) -> None:
        if g is self.c.FALSE:
            return
        n = self.nodes[i]
        k = n.kind
        if k is Kind.ACTION or k is Kind.CHECK:
            self.tick_leaf(n, g)
        elif k is Kind.SEQUENCE:
            self.tick_sequence(n, g)
        elif k is Kind.SELECTOR:
            self.tick_selector(n, g)
        elif k is Kind.PARALLEL:
            self.tick_parallel(n, g)
        else:
            self.tick_decorator(n, g)

    def stop_inv(self, i: int, g: FNode) -> None:
        """`stop(i, INVALID)` under guard g (a halt where the node is running, else a reset)."""
        if g is self.c.FALSE:
            return
        n = self.nodes[i]
        k = n.kind
        if k is Kind.ACTION or k is Kind.CHECK:
            self.stop_leaf_inv(n, g)
        elif k is Kind.PARALLEL:
            for ch in n.children:
                self.stop_inv(ch, self.c.and_(g, self.is_(self.st[ch], R)))
            self.stop_composite_inv(n, g)
        elif k is Kind.DECORATOR:
            self.stop_decorator_inv(n, g)
        else:
            self.stop_composite_inv(n, g)

    # ---- leaves
    def leaf_frame(self, n: NodeInfo) -> _Frame:
        lay = self.lay
        slots = {}
        if n.kind is Kind.ACTION:
            slots = {v.name: n.local_base + j for j, v in enumerate(n.action.locals)}  # type: ignore[union-attr]

        def var(name: str, scope: Scope) -> FNode:
            if scope is Scope.BLACKBOARD:
                return self.bb[lay.bb_index[name]]
            if scope is Scope.ENVIRONMENT:
                return self.env_now[lay.env_index[name]]
            return self.loc[slots[name]]

        return _Frame(var, dict(n.args), slots=slots)

    def leaf_exec(self, n: NodeInfo) -> "_Exec":
        lay, c = self.lay, self.c
        fr = self.leaf_frame(n)
        slots = fr.slots

        def write(scope: Scope, name: str, v: FNode, g: FNode) -> None:
            if scope is Scope.LOCAL:
                j = slots[name]
                self.loc[j] = c.ite(g, v, self.loc[j])
            else:
                j = lay.bb_index[name]
                self.bb[j] = c.ite(g, v, self.bb[j])

        def target_type(scope: Scope, name: str) -> Type:
            if scope is Scope.LOCAL:
                return lay.local_slots[slots[name]].decl.type  # type: ignore[return-value]
            return lay.bb_vars[lay.bb_index[name]].type  # type: ignore[return-value]

        return _Exec(self, n.path, fr, write, target_type)

    def tick_leaf(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        if n.kind is Kind.CHECK:
            v, f = self.ex.ev(n.check.expr, self.leaf_frame(n))  # type: ignore[union-attr]
            self.fault(FaultKind.DIV_ZERO, n.path, "", f, g)
            new = c.ite(v, self.code(S), self.code(F))
        else:
            new = self.leaf_exec(n).run_action(n.action.body, g)  # type: ignore[union-attr]
        self.put_st(n.index, g, new)
        self.put_obs(n.index, g, new)

    def stop_leaf_inv(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i = n.index
        halting = c.and_(g, self.is_(self.st[i], R))
        self.halt(i, halting)
        if n.kind is Kind.ACTION and n.action.on_halt and halting is not c.FALSE:  # type: ignore[union-attr]
            self.leaf_exec(n).run(n.action.on_halt, halting, [])  # type: ignore[union-attr]
        self.put_st(i, g, self.code(INV))

    # ---- Composite.stop(INVALID)
    def stop_composite_inv(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i = n.index
        was_running = self.is_(self.st[i], R)
        self.put_mem(i, g, c.num(NO_CHILD))
        for ch in n.children:
            self.stop_inv(ch, c.and_(g, c.not_(self.is_(self.st[ch], INV))))
        self.halt(i, c.and_(g, was_running))
        self.put_st(i, g, self.code(INV))

    # ---- Sequence.tick
    def tick_sequence(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i, ch = n.index, n.children
        if not ch:
            self.put_st(i, g, self.code(S))
            self.put_obs(i, g, self.code(S))
            return
        not_running = c.not_(self.is_(self.st[i], R))
        reset = c.and_(g, not_running)
        for k in ch:
            self.stop_inv(k, c.and_(reset, c.not_(self.is_(self.st[k], INV))))
        index = None
        if n.memory:
            mem = self.mem[i]
            resume = c.and_(c.not_(not_running), c.not_(c.eq(mem, c.num(NO_CHILD))))
            index = c.ite(resume, mem, c.num(0))
            self.put_mem(i, c.and_(g, c.not_(resume)), c.num(0))
        go = g
        fires = []
        for k, child in enumerate(ch):
            at = go if index is None else c.and_(go, c.le(index, c.num(k)))
            self.tick(child, at)
            cs = self.st[child]
            fire = c.and_(at, c.not_(self.is_(cs, S)))
            if n.memory and k + 1 < len(ch):
                self.put_mem(i, c.and_(at, self.is_(cs, S)), c.num(k + 1))
            fires.append(fire)
            go = c.and_(go, c.not_(fire))
        if not n.memory:
            # a child that does not succeed resets the later children (merged over k:
            # nothing else runs in this sequence after that child)
            for j, later in enumerate(ch):
                if j == 0:
                    continue
                cond = c.or_(*fires[:j])
                self.stop_inv(later, c.and_(cond, c.not_(self.is_(self.st[later], INV))))
        res = self.st[ch[-1]]
        for k in range(len(ch) - 2, -1, -1):
            res = c.ite(fires[k], self.st[ch[k]], res)
        new = c.ite(go, self.code(S), res)
        self.put_st(i, g, new)
        self.put_obs(i, g, new)

    # ---- Selector.tick
    def tick_selector(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i, ch = n.index, n.children
        if not ch:
            self.put_st(i, g, self.code(F))
            self.put_obs(i, g, self.code(F))
            return
        self.put_mem(i, c.and_(g, c.not_(self.is_(self.st[i], R))), c.num(0))
        index = None
        if n.memory:
            index = self.mem[i]
            for j, k in enumerate(ch):
                self.stop_inv(k, c.and_(g, c.lt(c.num(j), index), c.not_(self.is_(self.st[k], INV))))
        previous = self.mem[i]
        go = g
        fires = []
        for k, child in enumerate(ch):
            at = go if index is None else c.and_(go, c.le(index, c.num(k)))
            self.tick(child, at)
            cs = self.st[child]
            fire = c.and_(at, c.or_(self.is_(cs, R), self.is_(cs, S)))
            self.put_mem(i, fire, c.num(k))
            fires.append(fire)
            go = c.and_(go, c.not_(fire))
        for j, later in enumerate(ch):
            if j == 0:
                continue
            cond = c.or_(*(c.and_(fires[k], c.not_(c.eq(previous, c.num(k)))) for k in range(j)))
            self.stop_inv(later, c.and_(cond, c.not_(self.is_(self.st[later], INV))))
        res = self.st[ch[-1]]
        for k in range(len(ch) - 2, -1, -1):
            res = c.ite(fires[k], self.st[ch[k]], res)
        new = c.ite(go, self.code(F), res)
        self.put_mem(i, c.and_(g, go), c.num(len(ch) - 1))
        self.put_st(i, g, new)
        self.put_obs(i, g, new)

    # ---- Parallel.tick
    def tick_parallel(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i, ch = n.index, n.children
        if not ch:
            self.put_st(i, g, self.code(S))
            self.put_obs(i, g, self.code(S))
            return
        reset = c.and_(g, c.not_(self.is_(self.st[i], R)))
        for k in ch:
            self.stop_inv(k, c.and_(reset, c.not_(self.is_(self.st[k], INV))))
        for k in ch:
            gk = g
            if n.synchronise:
                gk = c.and_(g, c.not_(self.is_(self.st[k], S)))
            self.tick(k, gk)
        any_f = c.or_(*(self.is_(self.st[k], F) for k in ch))
        if n.policy is ParallelPolicy.SUCCESS_ON_ALL:
            ok = c.and_(*(self.is_(self.st[k], S) for k in ch))
        elif n.policy is ParallelPolicy.SUCCESS_ON_ONE:
            ok = c.or_(*(self.is_(self.st[k], S) for k in ch))
        else:
            ok = c.and_(*(self.is_(self.st[k], S) for k in n.selected))
        new = c.ite(any_f, self.code(F), c.ite(ok, self.code(S), self.code(R)))
        done = c.and_(g, c.not_(self.is_(new, R)))
        for k in ch:
            self.stop_inv(k, c.and_(done, self.is_(self.st[k], R)))
        self.put_st(i, g, new)
        self.put_obs(i, g, new)

    # ---- Decorator.tick / stop
    def tick_decorator(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i, child = n.index, n.children[0]
        if n.decorator is DecoratorKind.ONE_SHOT:
            final = c.not_(c.eq(self.mem[i], self.code(INV)))
            g1 = c.and_(g, final)
            new1 = self.mem[i]
            self.stop_decorator_fin(n, new1, c.and_(g1, c.not_(self.is_(new1, R))))
            self.put_st(i, g1, new1)
            self.put_obs(i, g1, new1)
            g = c.and_(g, c.not_(final))
            if g is c.FALSE:
                return
        if n.decorator.takes_count:
            self.put_mem(i, c.and_(g, c.not_(self.is_(self.st[i], R))), c.num(0))
        self.tick(child, g)
        cs = self.st[child]
        new = self.update_decorator(n, cs, g)
        self.stop_decorator_fin(n, new, c.and_(g, c.not_(self.is_(new, R))))
        self.put_st(i, g, new)
        self.put_obs(i, g, new)

    def update_decorator(self, n: NodeInfo, cs: FNode, g: FNode) -> FNode:
        c = self.c
        d, i = n.decorator, n.index
        remap = _REMAP.get(d)  # type: ignore[arg-type]
        if remap is not None:
            out = cs
            for src, dst in remap.items():
                out = c.ite(self.is_(cs, src), self.code(dst), out)
            return out
        if d is DecoratorKind.REPEAT:
            succ = self.is_(cs, S)
            self.put_mem(i, c.and_(g, succ), c.add(self.mem[i], c.num(1)))
            done = c.eq(self.mem[i], c.num(n.count))
            return c.ite(self.is_(cs, F), self.code(F),
                         c.ite(succ, c.ite(done, self.code(S), self.code(R)), self.code(R)))
        if d is DecoratorKind.RETRY:
            fail = self.is_(cs, F)
            self.put_mem(i, c.and_(g, fail), c.add(self.mem[i], c.num(1)))
            more = c.lt(self.mem[i], c.num(n.count))
            return c.ite(fail, c.ite(more, self.code(R), self.code(F)),
                         c.ite(self.is_(cs, R), self.code(R), self.code(S)))
        if d is DecoratorKind.TIMEOUT:
            self.put_mem(i, g, c.add(self.mem[i], c.num(1)))
            expired = c.and_(self.is_(cs, R), c.le(c.num(n.count), self.mem[i]))
            self.stop_inv(n.children[0], c.and_(g, expired))
            return c.ite(expired, self.code(F), cs)
        return cs  # one_shot without a final status passes the child's status through

    def stop_decorator_fin(self, n: NodeInfo, new: FNode, g: FNode) -> None:
        """`stop(i, new)` with new success or failure, under guard g."""
        c = self.c
        if g is c.FALSE:
            return
        i, child = n.index, n.children[0]
        if n.decorator is DecoratorKind.ONE_SHOT:
            ends = _ONE_SHOT_ENDS[n.one_shot]  # type: ignore[index]
            record = c.and_(g, c.eq(self.mem[i], self.code(INV)), c.or_(*(self.is_(new, e) for e in ends)))
            self.put_mem(i, record, new)
        self.stop_inv(child, c.and_(g, self.is_(self.st[child], R)))
        self.put_st(i, g, new)

    def stop_decorator_inv(self, n: NodeInfo, g: FNode) -> None:
        c = self.c
        i, child = n.index, n.children[0]
        was_running = self.is_(self.st[i], R)
        self.halt(i, c.and_(g, was_running))
        self.stop_inv(child, g)
        # `if child.status == RUNNING: stop(child)` cannot fire any more: the child is invalid
        self.put_st(i, g, self.code(INV))


class _Exec:
    """Statements of one owner (a leaf path, or `environment`) run under guards."""

    def __init__(self, step: _Step, owner: str, frame: _Frame,
                 write: Callable[[Scope, str, FNode, FNode], None],
                 target_type: Callable[[Scope, str], Type]):
        self.step = step
        self.c = step.c
        self.owner = owner
        self.frame = frame
        self.write = write
        self.target_type = target_type

    def ev(self, e: Expr, g: FNode, variable: str = "") -> FNode:
        v, f = self.step.ex.ev(e, self.frame)
        self.step.fault(FaultKind.DIV_ZERO, self.owner, variable, f, g)
        return v

    def run_action(self, stmts, g: FNode) -> FNode:
        """Run an action body under g; the status of the `return` reached."""
        returns: list[tuple[FNode, FNode]] = []
        self.run(stmts, g, returns)
        if not returns:  # pragma: no cover - the front end rejects (E125)
            raise Unsupported(f"action '{self.owner}' has no return")
        res = returns[-1][1]
        for gi, si in reversed(returns[:-1]):
            res = self.c.ite(gi, si, res)
        return res

    def run(self, stmts, g: FNode, returns: list) -> FNode:
        """Run `stmts` under g; the guard under which they fall through (no return)."""
        c = self.c
        for s in stmts:
            if g is c.FALSE:
                return g
            if isinstance(s, Assign):
                self.assign(s, g)
            elif isinstance(s, If):
                rest = g
                falls = []
                for cond, body in s.branches:
                    cv = self.ev(cond, rest)
                    falls.append(self.run(body, c.and_(rest, cv), returns))
                    rest = c.and_(rest, c.not_(cv))
                falls.append(self.run(s.orelse, rest, returns))
                g = c.or_(*falls)
            elif isinstance(s, Return):
                if len(s.statuses) == 1:
                    st = self.step.code(STATUS_CODES[s.statuses[0]])
                else:
                    codes = [STATUS_CODES[x] for x in s.statuses]
                    st = self.step.choice(self.owner, s.label, SORT_STATUS, g,
                                          lambda x: c.or_(*(c.eq(x, c.code(k, SORT_STATUS)) for k in codes)),
                                          None)
                returns.append((g, st))
                g = c.FALSE
        return g

    def assign(self, s: Assign, g: FNode) -> None:
        c, step = self.c, self.step
        scope = s.scope or Scope.BLACKBOARD
        t = self.target_type(scope, s.target)
        sort = _sort_of(t)
        val = s.value
        if isinstance(val, Exactly):
            v = self.ev(val.expr, g, s.target)
        elif isinstance(val, OneOf):
            items = [self.ev(it, g, s.target) for it in val.items]
            v = step.choice(self.owner, val.label, sort, g,
                            lambda x: c.or_(*(c.eq(x, it) for it in items)), t,
                            _item_values(val.items, t))
        elif isinstance(val, InRange):
            lo = self.ev(val.lo, g, s.target)
            hi = self.ev(val.hi, g, s.target)
            step.fault(FaultKind.EMPTY_CHOICE, self.owner, s.target, c.lt(hi, lo), g)
            v = step.choice(self.owner, val.label, sort, g,
                            lambda x: c.and_(c.le(lo, x), c.le(x, hi)), t,
                            _range_values(val.lo, val.hi))
        elif isinstance(val, AnyValue):
            dom = self.step.sm._type_domain(t)
            v = step.choice(self.owner, val.label, sort, g, dom, t, t.values())
        else:  # pragma: no cover - the model has no other choice kind
            raise Unsupported(type(val).__name__)
        if isinstance(t, IntType):
            step.fault(FaultKind.RANGE, self.owner, s.target, c.not_(c.in_range(v, t.lo, t.hi)), g, v)
        self.write(scope, s.target, v, g)


def _item_values(items, t: Type) -> tuple:
    """The values a `{..}` choice can take, as far as the types tell (for expansions)."""
    if isinstance(t, IntType):
        lo = min(getattr(i.type, "lo", t.lo) for i in items)
        hi = max(getattr(i.type, "hi", t.hi) for i in items)
        return tuple(range(lo, hi + 1))
    return t.values()


def _range_values(lo: Expr, hi: Expr) -> tuple:
    a = getattr(lo.type, "lo", 0)
    b = getattr(hi.type, "hi", 0)
    return tuple(range(a, b + 1))


# ------------------------------------------------------------------ cache

_CACHE: dict[tuple, tuple[weakref.ref, SymbolicMission]] = {}


def symbolic_mission(m: Mission, encoding: Encoding | str = Encoding.BV,
                     observe: Observe | str = Observe.SPECS) -> SymbolicMission:
    """The (cached) symbolic transition system of `m`."""
    key = (id(m), Encoding(encoding), Observe(observe))
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is m:
        return hit[1]
    sm = SymbolicMission(m, encoding, observe)
    _CACHE[key] = (weakref.ref(m, lambda _r, key=key: _CACHE.pop(key, None)), sm)
    return sm


def domain_is_invariant(sm: SymbolicMission) -> bool:
    """Whether the domain constraints hold initially and after every tick, as the encoding
    intends (induction and PDR start from states within them). One solver query over
    `trans`; the tests run it on the examples and on random missions."""
    c = sm.c
    nxt = {sv.cur: sv.nxt for sv in sm.state_vars}
    solver = sm.env.factory.Solver(name="z3")
    solver.add_assertion(c.or_(c.and_(sm.init, c.not_(sm.domain)),
                               c.and_(sm.domain, sm.trans,
                                      c.not_(sm.env.substituter.substitute(sm.domain, nxt)))))
    return not solver.solve()


def mission_ts(sm: SymbolicMission):
    """The mission's `SymTS` (see `system.py`)."""
    from bt_dsl.verify.symbolic.system import SymTS

    return SymTS(sm.env, sm.c, [v.cur for v in sm.state_vars], [v.nxt for v in sm.state_vars],
                 list(sm.inputs), sm.init, sm.trans, sm.domain,
                 names=[v.name for v in sm.state_vars])
