"""The compiled successor function: a mission's tick as generated Python, for exploration.

`CompiledMission(m)` generates one Python module per mission and `exec`s it. The generated
code mirrors `bt_dsl.interp.engine` method by method, specialised per node (children,
memory flags, policies and counts are constants; reactive composites are unrolled), so it
must give exactly the interpreter's successors -- `tests/verify/test_compiled_*.py` checks
that on random missions, for every reachable state.

A compiled state is a tuple `(values, status, memory, observed, halted)`:
- `values`: environment, blackboard and locals (Layout order), enums as member indices;
- `status` / `observed`: `bytes`, one status code per node (pre-order): 0 success,
  1 failure, 2 running, 3 invalid;
- `memory`: one entry per node that keeps memory (sequence, selector, repeat/retry/timeout,
  one_shot), `NONE` for the interpreter's None; `bytes` when every value fits, else a tuple;
- `halted`: sorted node indices halted in the tick that produced the state.
`decode` / `encode` convert to and from the interpreter's `State`.

Every node's status is computed once per tick; nondeterministic choices are enumerated by
re-running the tick with each sequence of pick indices (depth first, in the interpreter's
order), so inputs can be recovered by replaying the picks with recording on.
"""

from __future__ import annotations

import itertools
from typing import Any, Callable

from bt_dsl.interp.faults import ENVIRONMENT, Fault, FaultKind
from bt_dsl.interp.layout import Kind, Layout, layout, to_json
from bt_dsl.interp.state import State
from bt_dsl.interp.valuations import InitValuations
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
    Temporal,
    Type,
    UnOp,
    Unary,
    VarRef,
    walk,
    walk_stmts,
)
from bt_dsl.model.tree import ONE_SHOT_ENDS, STATUS_REMAP
from bt_dsl.verify.ts import StepError

S, F, R, INV = 0, 1, 2, 3
#: subtrees without actions at least this big get their tick and stop cached
MEMO_MIN_NODES = 6
#: a cache is emptied when it grows past this many entries
MEMO_LIMIT = 50_000
CODE = {Status.SUCCESS: S, Status.FAILURE: F, Status.RUNNING: R, Status.INVALID: INV}
STATUS_OF = {v: k for k, v in CODE.items()}
_STATUS_NAMES = tuple(STATUS_OF[c].value for c in range(4))

_REMAP = {k: {CODE[a]: CODE[b] for a, b in m.items()} for k, m in STATUS_REMAP.items()}
_ONE_SHOT_ENDS = {p: tuple(CODE[s] for s in ends) for p, ends in ONE_SHOT_ENDS.items()}


class Unsupported(Exception):
    """The mission uses something the compiler does not handle; use the interpreter."""


class CFault(Exception):
    """A run-time fault inside generated code (cheap: no message until needed)."""

    def __init__(self, kind: FaultKind, node: str, variable: str, value: Any, detail: str):
        self.kind, self.node, self.variable, self.value, self.detail = kind, node, variable, value, detail

    def fault(self, tick: int) -> Fault:
        return Fault(self.kind, tick, self.node, self.variable, self.value, self.detail)


def _div(a, b, node, var):
    if b == 0:
        raise CFault(FaultKind.DIV_ZERO, node, var, None, "division by zero")
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def _mod(a, b, node, var):
    if b == 0:
        raise CFault(FaultKind.DIV_ZERO, node, var, None, "modulo by zero")
    q = abs(a) // abs(b)
    q = q if (a >= 0) == (b >= 0) else -q
    return a - b * q


def _dedupe(values: tuple) -> tuple:
    out: list = []
    for v in values:
        if not any(type(v) is type(o) and v == o for o in out):
            out.append(v)
    return tuple(out)


def encode_value(v: Any, t: Type | None) -> Any:
    if isinstance(t, EnumType):
        return t.members.index(v)
    return v


def decode_value(v: Any, t: Type | None) -> Any:
    if isinstance(t, EnumType):
        return t.members[v]
    if isinstance(t, BoolType):
        return bool(v)
    return v


def _dec(t: Type | None):
    """How a recorded pick turns back into its JSON value: enum members by index, else as is."""
    return t.members if isinstance(t, EnumType) else None


def type_codes(t: Type) -> tuple:
    if isinstance(t, EnumType):
        return tuple(range(len(t.members)))
    return t.values()


# ---------------------------------------------------------------- expressions


class _Ctx:
    """How generated code reaches names in one place (a leaf, the environment, a state)."""

    def __init__(self, var: Callable[[str, Scope], str], params: dict[str, Any] | None = None,
                 status: Callable[[str], str] | None = None, owner: str = "", variable: str = ""):
        self.var = var
        self.params = params or {}
        self.status = status
        self.owner = owner
        self.variable = variable

    def at(self, variable: str) -> "_Ctx":
        return _Ctx(self.var, self.params, self.status, self.owner, variable)


def literal(v: Any, t: Type | None) -> str:
    return repr(encode_value(v, t))


def cx(e: Expr, c: _Ctx) -> str:
    """Python source for expression `e`, with values encoded as in compiled states."""
    if isinstance(e, (BoolLit, IntLit)):
        return repr(e.value)
    if isinstance(e, StatusLit):
        return repr(CODE[e.value])
    if isinstance(e, ConstRef):
        return literal(e.value, e.type)
    if isinstance(e, EnumLit):
        return repr(e.type.members.index(e.member)) if isinstance(e.type, EnumType) else _bad(e)
    if isinstance(e, VarRef):
        return c.var(e.name, e.scope)
    if isinstance(e, ParamRef):
        return literal(c.params[e.name], e.type)
    if isinstance(e, NodeRef):
        if c.status is None:
            raise Unsupported("a node reference outside a spec")
        code = c.status(e.path)
        if e.attr is NodeAttr.STATUS:
            return code
        if e.attr is NodeAttr.ACTIVE:
            return f"({code} != 3)"
        return f"({code} == {CODE[Status(e.attr.value)]})"
    if isinstance(e, Unary):
        a = cx(e.arg, c)
        return f"(not {a})" if e.op is UnOp.NOT else f"(-{a})"
    if isinstance(e, Binary):
        a, b = cx(e.left, c), cx(e.right, c)
        op = e.op
        if op is BinOp.AND:
            return f"({a} and {b})"
        if op is BinOp.OR:
            return f"({a} or {b})"
        if op is BinOp.IMPLIES:
            return f"((not {a}) or {b})"
        if op in (BinOp.IFF, BinOp.EQ):
            return f"({a} == {b})"
        if op is BinOp.DIV:
            return f"_div({a}, {b}, {c.owner!r}, {c.variable!r})"
        if op is BinOp.MOD:
            return f"_mod({a}, {b}, {c.owner!r}, {c.variable!r})"
        sym = {BinOp.NE: "!=", BinOp.LT: "<", BinOp.LE: "<=", BinOp.GT: ">", BinOp.GE: ">=",
               BinOp.ADD: "+", BinOp.SUB: "-", BinOp.MUL: "*"}[op]
        return f"({a} {sym} {b})"
    if isinstance(e, Ite):
        return f"({cx(e.then, c)} if {cx(e.cond, c)} else {cx(e.other, c)})"
    if isinstance(e, InSet):
        items = ", ".join(cx(i, c) for i in e.items)
        return f"({cx(e.elem, c)} in ({items},))"
    if isinstance(e, Call):
        args = [cx(a, c) for a in e.args]
        if e.func is Func.MIN:
            return f"min({', '.join(args)})" if len(args) > 1 else args[0]
        if e.func is Func.MAX:
            return f"max({', '.join(args)})" if len(args) > 1 else args[0]
        if e.func is Func.ABS:
            return f"abs({args[0]})"
        return "(" + " + ".join(f"(1 if {a} else 0)" for a in args) + ")"
    if isinstance(e, Temporal):
        raise Unsupported("temporal operator in a state expression")
    return _bad(e)


def _bad(e: Expr) -> str:
    raise Unsupported(f"cannot compile {type(e).__name__}")


# ---------------------------------------------------------------- the generator


class _Src:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, indent: int, text: str) -> None:
        self.lines.append("    " * indent + text)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


class CompiledMission:
    """A mission's transition system as generated code over compact states."""

    def __init__(self, m: Mission, memo_min_nodes: int | None = MEMO_MIN_NODES):
        """`memo_min_nodes`: cache subtrees without actions from this size on (None: never)."""
        self.m = m
        self.memo_min_nodes = memo_min_nodes
        self.lay: Layout = layout(m)
        lay = self.lay
        self.n_env, self.n_bb, self.n_loc = len(lay.env_vars), len(lay.bb_vars), len(lay.local_slots)
        self.value_types: list[Type] = ([v.type for v in lay.env_vars] + [v.type for v in lay.bb_vars]
                                        + [s.decl.type for s in lay.local_slots])
        # memory slots: which nodes keep memory, and whether bytes can hold every value
        self.mem_slot: dict[int, int] = {}
        biggest = 0
        for n in lay.nodes:
            if n.kind in (Kind.SEQUENCE, Kind.SELECTOR):
                self.mem_slot[n.index] = len(self.mem_slot)
                biggest = max(biggest, len(n.children))
            elif n.kind is Kind.DECORATOR and (n.decorator.takes_count or n.decorator is DecoratorKind.ONE_SHOT):
                self.mem_slot[n.index] = len(self.mem_slot)
                biggest = max(biggest, n.count + 1)
        self.mem_bytes = biggest < 250
        self._plan_can_run()
        self._plan_memo()
        self.NONE = 255 if self.mem_bytes else -1
        self.source = self._generate()
        self.ns: dict[str, Any] = {"_div": _div, "_mod": _mod, "_dedupe": _dedupe, "CFault": CFault,
                                   "FaultKind": FaultKind}
        exec(compile(self.source, f"<compiled {m.name}>", "exec"), self.ns)  # noqa: S102
        self._env_cache: dict = {}
        self._pred_cache: dict[Expr, Callable] = {}

    # ---- nodes that can never be RUNNING ----
    def _plan_can_run(self) -> None:
        """`can_run[i]`: node i may return RUNNING (a sound over-approximation). A sequence
        or selector that never runs has no live memory (py_trees' current child is reset on
        every tick and normalised away), which the generator exploits."""
        nodes = self.lay.nodes
        can = [True] * len(nodes)
        for i in range(len(nodes) - 1, -1, -1):
            n = nodes[i]
            kids = any(can[c] for c in n.children)
            if n.kind is Kind.CHECK:
                can[i] = False
            elif n.kind is Kind.ACTION:
                can[i] = any(isinstance(st, Return) and Status.RUNNING in st.statuses
                             for st in walk_stmts(n.action.body))
            elif n.kind in (Kind.SEQUENCE, Kind.SELECTOR, Kind.PARALLEL):
                can[i] = kids
            elif n.decorator in (DecoratorKind.RUNNING_IS_FAILURE, DecoratorKind.RUNNING_IS_SUCCESS):
                can[i] = False
            elif n.decorator in (DecoratorKind.FAILURE_IS_RUNNING, DecoratorKind.SUCCESS_IS_RUNNING,
                                 DecoratorKind.REPEAT, DecoratorKind.RETRY):
                can[i] = True
            else:  # inverter, the other remaps, timeout, one_shot pass the child's running on
                can[i] = kids
        self.can_run = can

    def _static(self, n) -> bool:
        return n.kind in (Kind.SEQUENCE, Kind.SELECTOR) and not self.can_run[n.index]

    def _gen_static_composite(self, out: _Src, n) -> None:
        """tick() of a sequence or selector that is never RUNNING, so never RUNNING at the
        start of a tick: its current child starts at 0 (memory or not) and ends up None."""
        i, ch = n.index, n.children
        if n.kind is Kind.SEQUENCE:
            # not RUNNING: every child with a status is stopped first, so the children after
            # a failing one are already invalid
            self._stop_children_unless_invalid(out, 1, ch)
            for c in ch:
                out(1, self._tick_call(c))
                out(1, f"if ST[{c}] != 0:")
                out(2, f"ST[{i}] = OBS[{i}] = ST[{c}]")
                out(2, "return")
            out(1, f"ST[{i}] = OBS[{i}] = 0")
            return
        for k, c in enumerate(ch):
            out(1, self._tick_call(c))
            out(1, f"if ST[{c}] == 0:")
            # the previous current child is 0: only a later success stops the rest
            if k > 0:
                self._stop_children_unless_invalid(out, 2, ch[k + 1:])
            out(2, f"ST[{i}] = OBS[{i}] = 0")
            out(2, "return")
        out(1, f"ST[{i}] = OBS[{i}] = 1")

    # ---- memoised subtrees ----
    def _plan_memo(self) -> None:
        """Find the maximal subtrees without actions: their tick is a function of the
        variables their checks read and of their own status and memory slices (pre-order
        makes both contiguous), so the generated code caches it."""
        nodes = self.lay.nodes
        n = len(nodes)
        size = [1] * n
        pure = [True] * n
        for i in range(n - 1, -1, -1):
            for c in nodes[i].children:
                size[i] += size[c]
                pure[i] = pure[i] and pure[c]
            if nodes[i].kind is Kind.ACTION:
                pure[i] = False
        self.size = size
        self.memo_roots: dict[int, tuple] = {}
        stack = [0]
        while stack:
            i = stack.pop()
            if pure[i] and self.memo_min_nodes is not None and size[i] >= self.memo_min_nodes:
                slots = [self.mem_slot[j] for j in range(i, i + size[i]) if j in self.mem_slot]
                reads: list[str] = []
                for j in range(i, i + size[i]):
                    if nodes[j].kind is Kind.CHECK:
                        for x in walk(nodes[j].check.expr):
                            if isinstance(x, VarRef):
                                code = (f"BB[{self.lay.bb_index[x.name]}]" if x.scope is Scope.BLACKBOARD
                                        else f"ENV[{self.lay.env_index[x.name]}]")
                                if code not in reads:
                                    reads.append(code)
                span = (min(slots), max(slots) + 1) if slots else None
                self.memo_roots[i] = (i + size[i], span, tuple(reads))
                continue
            stack.extend(nodes[i].children)

    def _tick_call(self, c: int) -> str:
        n = self.lay.nodes[c]
        if n.kind is Kind.CHECK:
            return f"ST[{c}] = OBS[{c}] = 0 if {cx(n.check.expr, self._leaf_ctx(n))} else 1"
        if n.kind is Kind.ACTION:
            # stop(new) with new success/failure only sets the status
            return f"ST[{c}] = OBS[{c}] = u{c}()"
        return f"t{c}()"

    def _stop_call(self, c: int) -> str:
        """stop(c, INVALID); a check is never RUNNING, so that only resets its status."""
        if self.lay.nodes[c].kind is Kind.CHECK:
            return f"ST[{c}] = 3"
        return f"p{c}(3)"

    def _gen_memo(self, out: _Src, i: int) -> None:
        end, span, reads = self.memo_roots[i]
        mem_key = f", bytes(MEM[{span[0]}:{span[1]}])" if span and self.mem_bytes else \
            (f", tuple(MEM[{span[0]}:{span[1]}])" if span else "")
        mem_set = f"MEM[{span[0]}:{span[1]}] = hit[3]" if span else "pass"
        read_key = "".join(f"{r}, " for r in reads)
        out(0, f"MT{i} = {{}}")
        out(0, f"def t{i}():")
        out(1, f"key = ({read_key}bytes(ST[{i}:{end}]){mem_key})")
        out(1, f"hit = MT{i}.get(key)")
        out(1, "if hit is None:")
        out(2, "h0 = len(HAL)")
        out(2, f"t{i}_raw()")
        out(2, f"hit = (bytes(ST[{i}:{end}]), bytes(OBS[{i}:{end}]), tuple(HAL[h0:]){mem_key.replace('MEM', 'MEM') if span else ', None'})")
        out(2, f"if len(MT{i}) > {MEMO_LIMIT}: MT{i}.clear()")
        out(2, f"MT{i}[key] = hit")
        out(2, "return")
        out(1, f"ST[{i}:{end}] = hit[0]")
        out(1, f"OBS[{i}:{end}] = hit[1]")
        out(1, "if hit[2]: HAL.extend(hit[2])")
        out(1, mem_set)
        out(0, f"MP{i} = {{}}")
        out(0, f"def p{i}(new):")
        out(1, f"if new != 3: return p{i}_raw(new)")
        out(1, f"key = (bytes(ST[{i}:{end}]){mem_key})")
        out(1, f"hit = MP{i}.get(key)")
        out(1, "if hit is None:")
        out(2, "h0 = len(HAL)")
        out(2, f"p{i}_raw(3)")
        out(2, f"hit = (bytes(ST[{i}:{end}]), None, tuple(HAL[h0:]){mem_key if span else ', None'})")
        out(2, f"if len(MP{i}) > {MEMO_LIMIT}: MP{i}.clear()")
        out(2, f"MP{i}[key] = hit")
        out(2, "return")
        out(1, f"ST[{i}:{end}] = hit[0]")
        out(1, "if hit[2]: HAL.extend(hit[2])")
        out(1, mem_set)

    # ---- generation ----
    def _generate(self) -> str:
        lay, out = self.lay, _Src()
        ne, nb = self.n_env, self.n_bb
        self.bb_off, self.loc_off = ne, ne + nb
        out(0, "# generated by bt_dsl.verify.compiled; mirrors bt_dsl.interp.engine")
        out(0, f"NONE = {self.NONE}")
        for n in lay.nodes:
            if n.index in self.memo_roots:
                self._gen_node(out, n, "_raw")
                self._gen_memo(out, n.index)
            else:
                self._gen_node(out, n)
        self._gen_env(out)
        self._gen_tick(out)
        return out.text()

    def _leaf_ctx(self, n) -> _Ctx:
        lay = self.lay
        slots = {v.name: n.local_base + j for j, v in enumerate(n.action.locals)} if n.kind is Kind.ACTION else {}

        def var(name: str, scope: Scope) -> str:
            if scope is Scope.BLACKBOARD:
                return f"BB[{lay.bb_index[name]}]"
            if scope is Scope.ENVIRONMENT:
                return f"ENV[{lay.env_index[name]}]"
            return f"LOC[{slots[name]}]"

        ctx = _Ctx(var, dict(n.args), owner=n.path)
        ctx.slots = slots  # type: ignore[attr-defined]
        return ctx

    def _gen_stmts(self, out: _Src, ind: int, stmts, ctx: _Ctx, target) -> None:
        """`target(scope, name) -> (lvalue, type)`."""
        if not stmts:
            out(ind, "pass")
            return
        for s in stmts:
            if isinstance(s, Assign):
                scope = s.scope or Scope.BLACKBOARD
                lv, t = target(scope, s.target)
                vc = ctx.at(s.target)
                c = s.value
                if isinstance(c, Exactly):
                    out(ind, f"v = {cx(c.expr, vc)}")
                elif isinstance(c, OneOf):
                    items = ", ".join(cx(i, vc) for i in c.items)
                    out(ind, f"v = PICK({ctx.owner!r}, {c.label!r}, _dedupe(({items},)), {_dec(t)!r})")
                elif isinstance(c, InRange):
                    out(ind, f"lo = {cx(c.lo, vc)}")
                    out(ind, f"hi = {cx(c.hi, vc)}")
                    out(ind, "if lo > hi:")
                    out(ind + 1, f"raise CFault(FaultKind.EMPTY_CHOICE, {ctx.owner!r}, {s.target!r}, None, f'{{lo}}..{{hi}}')")
                    out(ind, f"v = PICK({ctx.owner!r}, {c.label!r}, range(lo, hi + 1), None)")
                elif isinstance(c, AnyValue):
                    out(ind, f"v = PICK({ctx.owner!r}, {c.label!r}, {type_codes(t)!r}, {_dec(t)!r})")
                else:  # pragma: no cover
                    raise Unsupported(type(c).__name__)
                if isinstance(t, IntType):
                    out(ind, f"if not ({t.lo} <= v <= {t.hi}):")
                    out(ind + 1, f"raise CFault(FaultKind.RANGE, {ctx.owner!r}, {s.target!r}, v, {f'{t.lo}..{t.hi}'!r})")
                out(ind, f"{lv} = v")
            elif isinstance(s, If):
                for j, (cond, body) in enumerate(s.branches):
                    out(ind, f"{'if' if j == 0 else 'elif'} {cx(cond, ctx)}:")
                    self._gen_stmts(out, ind + 1, body, ctx, target)
                if s.orelse:
                    out(ind, "else:")
                    self._gen_stmts(out, ind + 1, s.orelse, ctx, target)
            elif isinstance(s, Return):
                codes = tuple(CODE[x] for x in s.statuses)
                if len(codes) == 1:
                    out(ind, f"return {codes[0]}")
                else:
                    out(ind, f"return PICK({ctx.owner!r}, {s.label!r}, {codes!r}, 's')")
            else:  # pragma: no cover
                raise Unsupported(type(s).__name__)

    def _leaf_target(self, n, ctx):
        lay = self.lay

        def target(scope: Scope, name: str):
            if scope is Scope.LOCAL:
                k = ctx.slots[name]
                return f"LOC[{k}]", lay.local_slots[k].decl.type
            return f"BB[{lay.bb_index[name]}]", lay.bb_vars[lay.bb_index[name]].type
        return target

    def _norm(self, out: _Src, ind: int, n) -> None:
        """The interpreter's `freeze` normalisation of node n's memory, done where n's status
        and memory were last written (its own tick or stop), which is equivalent."""
        i = n.index
        if self._static(n):
            return  # its memory is never written: None throughout
        if n.kind is Kind.SEQUENCE:
            if n.memory:
                out(ind, f"if ST[{i}] != 2: MEM[{self.mem_slot[i]}] = NONE")
            else:
                out(ind, f"MEM[{self.mem_slot[i]}] = NONE")
        elif n.kind is Kind.SELECTOR:
            out(ind, f"if ST[{i}] != 2: MEM[{self.mem_slot[i]}] = NONE")
        elif n.kind is Kind.DECORATOR and n.decorator.takes_count:
            out(ind, f"if ST[{i}] != 2: MEM[{self.mem_slot[i]}] = 0")

    def _stop_children_unless_invalid(self, out, ind, children) -> None:
        for c in children:
            out(ind, f"if ST[{c}] != 3: {self._stop_call(c)}")

    def _own_stop(self, out: _Src, ind: int, n, new: str) -> None:
        """stop(n, new) for a final status `new` of n itself (never INVALID): for a sequence
        or selector that only sets the status (and normalises memory)."""
        if n.kind in (Kind.SEQUENCE, Kind.SELECTOR):
            out(ind, f"ST[{n.index}] = {new}")
            self._norm(out, ind, n)
        else:
            out(ind, f"p{n.index}({new})")

    def _gen_node(self, out: _Src, n, suffix: str = "") -> None:
        i, k = n.index, n.kind
        ms = self.mem_slot.get(i)
        if k is Kind.CHECK and i != 0:
            return  # parents inline a check's tick and stop (`_tick_call`, `_stop_call`)
        # ---- stop(new)
        out(0, f"def p{i}{suffix}(new):")
        if k in (Kind.ACTION, Kind.CHECK):
            out(1, f"if new == 3 and ST[{i}] == 2:")
            out(2, f"HAL.append({i})")
            if k is Kind.ACTION and n.action.on_halt:
                out(2, f"h{i}()")
            out(1, f"ST[{i}] = new")
        elif k is Kind.DECORATOR:
            c = n.children[0]
            out(1, f"was_running = ST[{i}] == 2")
            if n.decorator is DecoratorKind.ONE_SHOT:
                ends = _ONE_SHOT_ENDS[n.one_shot]
                out(1, f"if MEM[{ms}] == NONE and new in {ends!r}: MEM[{ms}] = new")
            out(1, f"if new == 3 and was_running: HAL.append({i})")
            out(1, f"if new == 3: {self._stop_call(c)}")
            out(1, f"if ST[{c}] == 2: {self._stop_call(c)}")
            out(1, f"ST[{i}] = new")
        elif self._static(n):
            out(1, "if new == 3:")
            self._stop_children_unless_invalid(out, 2, n.children)
            out(2, "pass")
            out(1, f"ST[{i}] = new")
        else:
            if k is Kind.PARALLEL:
                for c in n.children:
                    out(1, f"if ST[{c}] == 2: {self._stop_call(c)}")
            out(1, f"was_running = ST[{i}] == 2")
            out(1, "if new == 3:")
            if ms is not None:
                out(2, f"MEM[{ms}] = NONE")
            self._stop_children_unless_invalid(out, 2, n.children)
            out(2, "pass")
            out(1, f"if new == 3 and was_running: HAL.append({i})")
            out(1, f"ST[{i}] = new")
        self._norm(out, 1, n)
        # ---- on_halt body, action body
        if k is Kind.ACTION:
            ctx = self._leaf_ctx(n)
            target = self._leaf_target(n, ctx)
            if n.action.on_halt:
                out(0, f"def h{i}():")
                self._gen_stmts(out, 1, n.action.on_halt, ctx, target)
            out(0, f"def u{i}():")
            self._gen_stmts(out, 1, n.action.body, ctx, target)
            out(1, f"raise CFault(FaultKind.RANGE, {n.path!r}, '', None, 'no status')")
        # ---- tick()
        out(0, f"def t{i}{suffix}():")
        if k is Kind.CHECK:
            out(1, self._tick_call(i))
        elif k is Kind.ACTION:
            # stop(new) with new success/failure only sets the status
            out(1, f"ST[{i}] = OBS[{i}] = u{i}()")
        elif self._static(n):
            self._gen_static_composite(out, n)
        elif k is Kind.SEQUENCE:
            self._gen_sequence(out, n, ms)
        elif k is Kind.SELECTOR:
            self._gen_selector(out, n, ms)
        elif k is Kind.PARALLEL:
            self._gen_parallel(out, n)
        else:
            self._gen_decorator(out, n, ms)

    def _gen_sequence(self, out: _Src, n, ms) -> None:
        i, ch = n.index, n.children
        out(1, "index = 0")
        out(1, f"if ST[{i}] != 2:")
        out(2, f"MEM[{ms}] = {0 if ch else 'NONE'}")
        self._stop_children_unless_invalid(out, 2, ch)
        if n.memory:
            out(1, f"elif MEM[{ms}] != NONE:")
            out(2, f"index = MEM[{ms}]")
        out(1, "else:")
        out(2, f"MEM[{ms}] = {0 if ch else 'NONE'}")
        if not ch:
            out(1, f"MEM[{ms}] = NONE")
            self._own_stop(out, 1, n, "0")
            out(1, f"OBS[{i}] = ST[{i}]")
            return
        for kk, c in enumerate(ch):
            if n.memory:
                out(1, f"if index <= {kk}:")
                ind = 2
            else:
                ind = 1
            out(ind, self._tick_call(c))
            out(ind, f"cs = ST[{c}]")
            out(ind, "if cs != 0:")
            if not n.memory:
                self._stop_children_unless_invalid(out, ind + 1, ch[kk + 1:])
            out(ind + 1, f"ST[{i}] = cs")
            self._norm(out, ind + 1, n)
            out(ind + 1, f"OBS[{i}] = cs")
            out(ind + 1, "return")
            if kk + 1 < len(ch):
                out(ind, f"MEM[{ms}] = {kk + 1}")
        self._own_stop(out, 1, n, "0")
        out(1, f"OBS[{i}] = 0")

    def _gen_selector(self, out: _Src, n, ms) -> None:
        i, ch = n.index, n.children
        out(1, f"if ST[{i}] != 2:")
        out(2, f"MEM[{ms}] = {0 if ch else 'NONE'}")
        if not ch:
            out(1, f"MEM[{ms}] = NONE")
            self._own_stop(out, 1, n, "1")
            out(1, f"OBS[{i}] = 1")
            return
        if n.memory:
            out(1, f"index = MEM[{ms}]")
            for kk, c in enumerate(ch):
                out(1, f"if index > {kk} and ST[{c}] != 3: {self._stop_call(c)}")
        out(1, f"previous = MEM[{ms}]")
        for kk, c in enumerate(ch):
            if n.memory:
                out(1, f"if index <= {kk}:")
                ind = 2
            else:
                ind = 1
            out(ind, self._tick_call(c))
            out(ind, f"cs = ST[{c}]")
            out(ind, "if cs == 2 or cs == 0:")
            out(ind + 1, f"MEM[{ms}] = {kk}")
            if ch[kk + 1:]:
                out(ind + 1, f"if previous != {kk}:")
                self._stop_children_unless_invalid(out, ind + 2, ch[kk + 1:])
            out(ind + 1, f"ST[{i}] = cs")
            self._norm(out, ind + 1, n)
            out(ind + 1, f"OBS[{i}] = cs")
            out(ind + 1, "return")
        self._own_stop(out, 1, n, "1")
        out(1, f"OBS[{i}] = 1")

    def _gen_parallel(self, out: _Src, n) -> None:
        i, ch = n.index, n.children
        out(1, f"if ST[{i}] != 2:")
        self._stop_children_unless_invalid(out, 2, ch)
        out(2, "pass")
        if not ch:
            out(1, f"p{i}(0)")
            out(1, f"OBS[{i}] = ST[{i}]")
            return
        for c in ch:
            if n.synchronise:
                out(1, f"if ST[{c}] != 0:")
                out(2, self._tick_call(c))
            else:
                out(1, self._tick_call(c))
        out(1, "new = 2")
        out(1, f"if {' or '.join(f'ST[{c}] == 1' for c in ch)}: new = 1")
        if n.policy is ParallelPolicy.SUCCESS_ON_ALL:
            cond = " and ".join(f"ST[{c}] == 0" for c in ch)
        elif n.policy is ParallelPolicy.SUCCESS_ON_ONE:
            cond = " or ".join(f"ST[{c}] == 0" for c in ch)
        else:
            cond = " and ".join(f"ST[{c}] == 0" for c in n.selected) or "True"
        out(1, f"elif {cond}: new = 0")
        out(1, f"if new != 2: p{i}(new)")
        out(1, f"ST[{i}] = OBS[{i}] = new")

    def _gen_decorator(self, out: _Src, n, ms) -> None:
        i, c, d = n.index, n.children[0], n.decorator
        if d is DecoratorKind.ONE_SHOT:
            out(1, f"if MEM[{ms}] != NONE:")
            out(2, f"new = MEM[{ms}]")
            out(2, f"if new != 2: p{i}(new)")
            out(2, f"ST[{i}] = OBS[{i}] = new")
            out(2, "return")
        if d.takes_count:
            out(1, f"if ST[{i}] != 2: MEM[{ms}] = 0")
        out(1, self._tick_call(c))
        out(1, f"cs = ST[{c}]")
        remap = _REMAP.get(d)
        if remap is not None:
            out(1, "new = cs")
            for a, b in remap.items():
                out(1, f"if cs == {a}: new = {b}")
        elif d is DecoratorKind.REPEAT:
            out(1, "if cs == 1: new = 1")
            out(1, "elif cs == 0:")
            out(2, f"MEM[{ms}] += 1")
            out(2, f"new = 0 if MEM[{ms}] == {n.count} else 2")
            out(1, "else: new = 2")
        elif d is DecoratorKind.RETRY:
            out(1, "if cs == 1:")
            out(2, f"MEM[{ms}] += 1")
            out(2, f"new = 2 if MEM[{ms}] < {n.count} else 1")
            out(1, "elif cs == 2: new = 2")
            out(1, "else: new = 0")
        elif d is DecoratorKind.TIMEOUT:
            out(1, f"MEM[{ms}] += 1")
            out(1, f"if cs == 2 and MEM[{ms}] >= {n.count}:")
            out(2, self._stop_call(c))
            out(2, "new = 1")
            out(1, "else: new = cs")
        else:
            out(1, "new = cs")
        out(1, f"if new != 2: p{i}(new)")
        out(1, f"ST[{i}] = OBS[{i}] = new")
        self._norm(out, 1, n)

    def _gen_env(self, out: _Src) -> None:
        """`envupd(prev, bb, free)`: the update block on the previous environment with the
        free inputs in place; `assumes_ok(env)`."""
        lay, m = self.lay, self.m

        def var(name: str, scope: Scope) -> str:
            if scope is Scope.ENVIRONMENT:
                return f"ENVW[{lay.env_index[name]}]"
            return f"BB0[{lay.bb_index[name]}]"

        ctx = _Ctx(var, owner=ENVIRONMENT)

        def target(scope: Scope, name: str):
            k = lay.env_index[name]
            return f"ENVW[{k}]", lay.env_vars[k].type

        out(0, "def envupd():")
        self._gen_stmts(out, 1, m.environment.update, ctx, target)
        out(0, "def assumes_ok(ENVW):")
        conds = [cx(a.expr, _Ctx(lambda name, scope: f"ENVW[{lay.env_index[name]}]")) for a in m.environment.assumes]
        out(1, f"return {' and '.join(conds) if conds else 'True'}")

    def _gen_tick(self, out: _Src) -> None:
        lay = self.lay
        to_bytes = "bytes(MEM)" if self.mem_bytes else "tuple(MEM)"
        out(0, "def tick(s, env):")
        out(1, "global BB, LOC, ST, MEM, OBS, HAL, ENV")
        out(1, "ENV = env")
        out(1, "vals = s[0]")
        out(1, f"BB = list(vals[{self.bb_off}:{self.loc_off}])")
        out(1, f"LOC = list(vals[{self.loc_off}:])")
        out(1, "ST = bytearray(s[1])")
        out(1, f"MEM = {'bytearray' if self.mem_bytes else 'list'}(s[2])")
        out(1, f"OBS = bytearray(b'\\x03' * {lay.n})")
        out(1, "HAL = []")
        out(1, "t0()")
        out(1, f"return (env + tuple(BB) + tuple(LOC), bytes(ST), {to_bytes}, bytes(OBS), "
               "tuple(sorted(set(HAL))) if HAL else ())")

    # ---- states ----
    def encode(self, s: State) -> tuple:
        types = self.value_types
        vals = tuple(encode_value(v, t) for v, t in zip((*s.env, *s.blackboard, *s.locals), types))
        mem = []
        for i, slot in sorted(self.mem_slot.items(), key=lambda p: p[1]):
            v = s.memory[i]
            mem.append(self.NONE if v is None else (CODE[v] if isinstance(v, Status) else v))
        return (vals, bytes(CODE[x] for x in s.status), bytes(mem) if self.mem_bytes else tuple(mem),
                bytes(CODE[x] for x in s.observed), tuple(s.halted))

    def decode(self, c: tuple) -> State:
        vals, st, mem, obs, halted = c
        types = self.value_types
        dec = [decode_value(v, t) for v, t in zip(vals, types)]
        ne, nb = self.n_env, self.n_bb
        memory: list = [None] * self.lay.n
        for n in self.lay.nodes:
            if n.kind is Kind.DECORATOR and n.decorator.takes_count:
                memory[n.index] = 0
        for i, slot in self.mem_slot.items():
            v = mem[slot]
            n = self.lay.nodes[i]
            if v == self.NONE:
                memory[i] = None
            elif n.kind is Kind.DECORATOR and n.decorator is DecoratorKind.ONE_SHOT:
                memory[i] = STATUS_OF[v]
            else:
                memory[i] = v
        return State(tuple(dec[:ne]), tuple(dec[ne:ne + nb]), tuple(dec[ne + nb:]),
                     tuple(STATUS_OF[x] for x in st), tuple(memory), tuple(STATUS_OF[x] for x in obs),
                     tuple(halted))

    def observation(self, c: tuple, tick: int) -> dict:
        """The output-trace line of compiled state `c` observed after `tick` (the same dict
        as `bt_dsl.interp.observation` of the decoded state, built without decoding)."""
        if not hasattr(self, "_obs_plan"):
            lay = self.lay
            ne, nb = self.n_env, self.n_bb
            env = sorted(((v.name, i, v.type) for i, v in enumerate(lay.env_vars)))
            bb = sorted(((v.name, ne + i, v.type) for i, v in enumerate(lay.bb_vars)))
            loc: dict[str, list] = {}
            for j, sl in enumerate(lay.local_slots):
                loc.setdefault(sl.leaf, []).append((sl.name, ne + nb + j, sl.decl.type))
            self._obs_plan = (env, bb, sorted((leaf, sorted(x)) for leaf, x in loc.items()))
        env, bb, loc = self._obs_plan
        vals, _, _, obs, halted = c
        paths = self.lay.paths
        return {
            "tick": tick,
            "env": {name: to_json(decode_value(vals[i], t)) for name, i, t in env},
            "blackboard": {name: to_json(decode_value(vals[i], t)) for name, i, t in bb},
            "locals": {leaf: {name: to_json(decode_value(vals[i], t)) for name, i, t in slots}
                       for leaf, slots in loc},
            "status": dict(zip(paths, map(_STATUS_NAMES.__getitem__, obs))),
            "halted": [paths[i] for i in halted],
        }

    # ---- the TransitionSystem protocol ----
    def initial_states(self):
        lay = self.lay
        vals = InitValuations(self.m, lay)
        nb, ne = len(lay.bb_vars), len(lay.env_vars)
        st = bytes([INV] * lay.n)
        mem = []
        for i, slot in sorted(self.mem_slot.items(), key=lambda p: p[1]):
            n = lay.nodes[i]
            mem.append(0 if n.kind is Kind.DECORATOR and n.decorator.takes_count else self.NONE)
        mem_c = bytes(mem) if self.mem_bytes else tuple(mem)
        for values in vals.tuples():
            ordered = (*values[nb:nb + ne], *values[:nb], *values[nb + ne:])
            enc = tuple(encode_value(v, t) for v, t in zip(ordered, self.value_types))
            yield {"tick": 0, "init": dict(sorted(vals.as_dict(values).items()))}, (enc, st, mem_c, st, ())

    def _env_outcomes(self, s: tuple) -> list:
        """Every sensing outcome from state s: (env tuple, None), or (the environment at the
        fault, CFault) for an update that faults."""
        vals = s[0]
        ne = self.n_env
        key = vals[: self.loc_off]
        hit = self._env_cache.get(key)
        if hit is not None:
            return hit
        ns, lay = self.ns, self.lay
        prev = vals[:ne]
        ns["BB0"] = vals[ne: self.loc_off]
        domains = [type_codes(lay.env_vars[i].type) for i in lay.free_env]
        out: list = []
        seen: set = set()
        for free in itertools.product(*domains):
            def run():
                w = list(prev)
                for i, v in zip(lay.free_env, free):
                    w[i] = v
                ns["ENVW"] = w
                ns["envupd"]()
                return tuple(w)
            for _, res in _paths(ns, run):
                if isinstance(res, CFault):
                    # the sensed environment at the fault, with the bad value in place, is
                    # what the interpreter's input trace gives for a faulting update
                    snap = list(ns["ENVW"])
                    if res.variable in lay.env_index:
                        snap[lay.env_index[res.variable]] = res.value
                    k = ("fault", res.kind, res.variable, res.value, tuple(snap))
                    if k not in seen:
                        seen.add(k)
                        out.append((tuple(snap), res))
                elif res not in seen:
                    seen.add(res)
                    if ns["assumes_ok"](res):
                        out.append((res, None))
        if len(self._env_cache) > 100_000:
            self._env_cache.clear()
        self._env_cache[key] = out
        return out

    def successors(self, s: tuple):
        ns = self.ns
        tick = ns["tick"]
        out = []
        seen: set = set()
        for env, fault in self._env_outcomes(s):
            if fault is not None:
                k = (fault.kind, fault.node, fault.variable, fault.value)
                if k not in seen:
                    seen.add(k)
                    out.append(((env, None), self._step_error(fault)))
                continue
            for picks, res in _paths(ns, lambda env=env: tick(s, env)):
                if isinstance(res, CFault):
                    k = (res.kind, res.node, res.variable, res.value)
                    if k not in seen:
                        seen.add(k)
                        out.append(((env, picks), self._step_error(res)))
                elif res not in seen:
                    seen.add(res)
                    out.append(((env, picks), res))
        return out

    def render_input(self, src: tuple, raw) -> dict:
        """The input-trace line (env, choices) of the step `raw` = (env, pick indices)."""
        if isinstance(raw, dict):  # an initial state's input is already rendered
            return raw
        env, picks = raw
        ns, lay = self.ns, self.lay
        # picks None: the environment update itself faults, before any leaf runs
        made = [] if picks is None else _run_picks(ns, lambda: ns["tick"](src, env), picks)
        env_json = {v.name: to_json(decode_value(env[i], v.type))
                    for i, v in sorted(enumerate(lay.env_vars), key=lambda p: p[1].name)}
        choices: dict[str, dict] = {}
        for node, label, value in made:
            choices.setdefault(node, {})[label] = value
        return {"env": env_json,
                "choices": {k: dict(sorted(v.items())) for k, v in sorted(choices.items())}}

    def _step_error(self, f: CFault) -> StepError:
        fault = f.fault(0)
        return StepError(fault.message.split(": ", 1)[1], f"{f.kind.value}:{f.variable}")

    def predicate(self, expr: Expr) -> Callable[[tuple], bool]:
        got = self._pred_cache.get(expr)
        if got is None:
            lay = self.lay
            bo = self.bb_off

            def var(name: str, scope: Scope) -> str:
                if scope is Scope.ENVIRONMENT:
                    return f"s[0][{lay.env_index[name]}]"
                if scope is Scope.BLACKBOARD:
                    return f"s[0][{bo + lay.bb_index[name]}]"
                raise Unsupported("a local in a spec")

            code = cx(expr, _Ctx(var, status=lambda p: f"s[3][{lay.index[p]}]"))
            got = eval(f"lambda s: bool({code})", dict(self.ns))  # noqa: S307
            self._pred_cache[expr] = got
        return got


def _run_picks(ns: dict, fn: Callable[[], Any], picks: tuple) -> list:
    """Run `fn` once with the given pick indices; the (node, label, JSON value) picks made."""
    made: list = []

    def pick(node, label, options, dec):
        v = options[picks[len(made)]]
        made.append((node, label, v if dec is None else STATUS_OF[v].value if dec == "s" else dec[v]))
        return v

    ns["PICK"] = pick
    try:
        fn()
    except CFault:
        pass
    return made


def _paths(ns: dict, fn: Callable[[], Any], record: bool = False):
    """Every sequence of picks `fn` can make (depth first, lexicographic in pick indices,
    like the interpreter's `Paths`); yields (picks, result or the CFault raised). With
    `record`, picks are (node, label, JSON value) triples, else indices."""
    stack: list[tuple[int, ...]] = [()]
    while stack:
        prefix = stack.pop()
        taken: list[int] = []
        arity: list[int] = []
        made: list = []

        def pick(node, label, options, dec):
            j = len(taken)
            idx = prefix[j] if j < len(prefix) else 0
            taken.append(idx)
            arity.append(len(options))
            v = options[idx]
            if record:
                made.append((node, label, v if dec is None else STATUS_OF[v].value if dec == "s"
                             else dec[v]))
            return v

        ns["PICK"] = pick
        try:
            result = fn()
        except CFault as exc:
            result = exc
        for j in range(len(prefix), len(taken)):
            for alt in range(arity[j] - 1, 0, -1):
                stack.append((*taken[:j], alt))
        yield made if record else tuple(taken), result
