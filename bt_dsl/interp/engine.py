"""The tick itself: statements, leaves, composites and decorators, as py_trees 2.6 runs them.

`TickRun` executes one tick of the root on a copy of a `State` (as mutable lists) and
freezes the result. Every node kind is a pair of methods mirroring the py_trees class of
the same meaning line by line: `_tick_<kind>` is its `tick()` generator (a node "yields
itself" where we set `observed`), `_stop_<kind>` its `stop()`; the comments name the
py_trees code they follow. Nondeterministic points call `pick(node, label, options)`,
supplied by the caller (a chooser, or the enumerator of `successors`).

`Exec` runs statements (action bodies, `on_halt`, the environment update) on a frame,
checking ranges; a fault raises `InterpError`.
"""

from __future__ import annotations

from typing import Any, Callable

from bt_dsl.errors import SemanticRuntimeError
from bt_dsl.interp.faults import Fault, FaultKind, InterpError
from bt_dsl.interp.layout import Kind, Layout, NodeInfo
from bt_dsl.interp.state import State
from bt_dsl.model import (
    AnyValue,
    Assign,
    DecoratorKind,
    EnumType,
    Exactly,
    Expr,
    If,
    InRange,
    IntType,
    OneOf,
    ParallelPolicy,
    Return,
    Scope,
    Status,
    Type,
)
from bt_dsl.model.tree import ONE_SHOT_ENDS, STATUS_REMAP
from bt_dsl.model.evaluate import evaluate

S, F, R, INV = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID

#: pick(node, label, options) -> one of options
Pick = Callable[[str, str, tuple], Any]



def type_values(t: Type) -> tuple:
    return t.values()


def initial_memory(lay: Layout) -> tuple:
    return tuple(0 if n.kind is Kind.DECORATOR and n.decorator.takes_count else None
                 for n in lay.nodes)


class Exec:
    """Runs statements for one owner (a leaf path, or `environment`) on a frame."""

    def __init__(self, owner: str, tick: int, frame, write: Callable[[Scope, str, Any], None],
                 target_type: Callable[[Scope, str], Type], pick: Pick):
        self.owner = owner
        self.tick = tick
        self.frame = frame
        self.write = write
        self.target_type = target_type
        self.pick = pick

    def ev(self, e: Expr, variable: str = "") -> Any:
        try:
            return evaluate(e, self.frame)
        except InterpError:
            raise
        except SemanticRuntimeError as exc:  # division or modulo by zero
            raise InterpError(Fault(FaultKind.DIV_ZERO, self.tick, self.owner, variable, None,
                                    str(exc))) from None

    def run(self, stmts) -> Status | None:
        """Run `stmts` in order; the status of the `return` reached, or None."""
        for s in stmts:
            if isinstance(s, Assign):
                self.assign(s)
            elif isinstance(s, If):
                for cond, body in s.branches:
                    if self.ev(cond):
                        r = self.run(body)
                        break
                else:
                    r = self.run(s.orelse)
                if r is not None:
                    return r
            elif isinstance(s, Return):
                if len(s.statuses) == 1:
                    return s.statuses[0]
                return self.pick(self.owner, s.label, s.statuses)
        return None

    def assign(self, s: Assign) -> None:
        scope = s.scope or Scope.BLACKBOARD
        t = self.target_type(scope, s.target)
        c = s.value
        if isinstance(c, Exactly):
            v = self.ev(c.expr, s.target)
        elif isinstance(c, OneOf):
            opts = tuple(_dedupe(self.ev(i, s.target) for i in c.items))
            v = self.pick(self.owner, c.label, opts)
        elif isinstance(c, InRange):
            lo, hi = self.ev(c.lo, s.target), self.ev(c.hi, s.target)
            if lo > hi:
                raise InterpError(Fault(FaultKind.EMPTY_CHOICE, self.tick, self.owner, s.target,
                                        None, f"{lo}..{hi}"))
            v = self.pick(self.owner, c.label, tuple(range(lo, hi + 1)))
        elif isinstance(c, AnyValue):
            v = self.pick(self.owner, c.label, type_values(t))
        else:  # pragma: no cover - the model has no other choice kind
            raise TypeError(type(c).__name__)
        if isinstance(t, IntType) and not t.contains(v):
            raise InterpError(Fault(FaultKind.RANGE, self.tick, self.owner, s.target, v,
                                    f"{t.lo}..{t.hi}"))
        if isinstance(t, EnumType) and v not in t.members:  # pragma: no cover - typed model
            raise InterpError(Fault(FaultKind.RANGE, self.tick, self.owner, s.target, v, t.name))
        self.write(scope, s.target, v)


def _dedupe(values) -> list:
    out: list = []
    for v in values:
        if not any(type(v) is type(o) and v == o for o in out):
            out.append(v)
    return out


class LeafFrame:
    """Names seen by one leaf instance: blackboard (live), sensed env, its locals, its args."""

    __slots__ = ("run", "slots", "params")

    def __init__(self, run: "TickRun", slots: dict[str, int], params: dict[str, Any]):
        self.run = run
        self.slots = slots
        self.params = params

    def var(self, name: str, scope: Scope):
        if scope is Scope.BLACKBOARD:
            return self.run.bb[self.run.lay.bb_index[name]]
        if scope is Scope.ENVIRONMENT:
            return self.run.env[self.run.lay.env_index[name]]
        return self.run.loc[self.slots[name]]

    def param(self, name: str):
        return self.params[name]

    def status(self, path: str) -> Status:  # pragma: no cover - leaves cannot read statuses
        raise LookupError(path)


class TickRun:
    """One tick of the root on a working copy of `state`, with environment `env` sensed."""

    def __init__(self, lay: Layout, state: State, env: tuple, tick: int, pick: Pick):
        self.lay = lay
        self.nodes: tuple[NodeInfo, ...] = lay.nodes
        self.env = env
        self.bb = list(state.blackboard)
        self.loc = list(state.locals)
        self.st = list(state.status)
        self.mem = list(state.memory)
        self.obs = [INV] * lay.n
        self.halted: set[int] = set()
        self.tick_no = tick
        self.pick = pick

    # ---- the whole tick ----
    def run(self) -> State:
        self.tick(0)
        return self.freeze()

    def freeze(self) -> State:
        """The state after the tick, with memory that py_trees never reads again normalised."""
        st, mem = self.st, self.mem
        for n in self.nodes:
            i = n.index
            if n.kind is Kind.SEQUENCE:
                # Sequence reads current_child only when RUNNING and with memory
                if not (n.memory and st[i] is R):
                    mem[i] = None
            elif n.kind is Kind.SELECTOR:
                # Selector resets current_child to the first child whenever it is not RUNNING
                if st[i] is not R:
                    mem[i] = None
            elif n.kind is Kind.DECORATOR and n.decorator.takes_count:
                # initialise() resets the counter on the next tick when not RUNNING
                if st[i] is not R:
                    mem[i] = 0
        return State(tuple(self.env), tuple(self.bb), tuple(self.loc), tuple(st), tuple(mem),
                     tuple(self.obs), tuple(sorted(self.halted)))

    # ---- dispatch: Behaviour.tick() / stop() of each class ----
    def tick(self, i: int) -> None:
        n = self.nodes[i]
        k = n.kind
        if k is Kind.ACTION or k is Kind.CHECK:
            self._tick_leaf(n)
        elif k is Kind.SEQUENCE:
            self._tick_sequence(n)
        elif k is Kind.SELECTOR:
            self._tick_selector(n)
        elif k is Kind.PARALLEL:
            self._tick_parallel(n)
        else:
            self._tick_decorator(n)

    def stop(self, i: int, new: Status) -> None:
        n = self.nodes[i]
        k = n.kind
        if k is Kind.ACTION or k is Kind.CHECK:
            self._stop_leaf(n, new)
        elif k is Kind.PARALLEL:
            self._stop_parallel(n, new)
        elif k is Kind.DECORATOR:
            self._stop_decorator(n, new)
        else:
            self._stop_composite(n, new)

    # ---- leaves: Behaviour.tick / Behaviour.stop ----
    def _tick_leaf(self, n: NodeInfo) -> None:
        # `if status != RUNNING: initialise()` -- leaves have nothing to initialise
        # (locals persist across ticks, by the language's definition)
        new = self._update_leaf(n)
        if new is not R:
            self.stop(n.index, new)
        self.st[n.index] = new
        self.obs[n.index] = new

    def _update_leaf(self, n: NodeInfo) -> Status:
        frame = self._frame(n)
        if n.kind is Kind.CHECK:
            ex = self._exec(n, frame)
            return S if ex.ev(n.check.expr) else F  # type: ignore[union-attr]
        status = self._exec(n, frame).run(n.action.body)  # type: ignore[union-attr]
        if status is None:  # pragma: no cover - the front end rejects (E125)
            raise SemanticRuntimeError(f"tick {self.tick_no}: action '{n.path}' ended without a status",
                                       tick=self.tick_no, node=n.path)
        return status

    def _stop_leaf(self, n: NodeInfo, new: Status) -> None:
        # Behaviour.stop: terminate(new) then status = new; a halt is terminate(INVALID)
        # while RUNNING, which is when on_halt runs
        if new is INV and self.st[n.index] is R:
            self.halted.add(n.index)
            if n.kind is Kind.ACTION and n.action.on_halt:  # type: ignore[union-attr]
                self._exec(n, self._frame(n)).run(n.action.on_halt)  # type: ignore[union-attr]
        self.st[n.index] = new

    def _frame(self, n: NodeInfo) -> LeafFrame:
        slots = {}
        if n.kind is Kind.ACTION:
            slots = {v.name: n.local_base + j for j, v in enumerate(n.action.locals)}  # type: ignore[union-attr]
        return LeafFrame(self, slots, dict(n.args))

    def _exec(self, n: NodeInfo, frame: LeafFrame) -> Exec:
        lay = self.lay

        def write(scope: Scope, name: str, v: Any) -> None:
            if scope is Scope.LOCAL:
                self.loc[frame.slots[name]] = v
            else:
                self.bb[lay.bb_index[name]] = v

        def target_type(scope: Scope, name: str) -> Type:
            if scope is Scope.LOCAL:
                return lay.local_slots[frame.slots[name]].decl.type  # type: ignore[return-value]
            return lay.bb_vars[lay.bb_index[name]].type  # type: ignore[return-value]

        return Exec(n.path, self.tick_no, frame, write, target_type, self.pick)

    # ---- Composite.stop ----
    def _stop_composite(self, n: NodeInfo, new: Status) -> None:
        i = n.index
        was_running = self.st[i] is R
        if new is INV:
            self.mem[i] = None  # current_child = None
            for c in n.children:
                if self.st[c] is not INV:
                    self.stop(c, INV)
        if new is INV and was_running:
            self.halted.add(i)
        self.st[i] = new

    # ---- Sequence.tick ----
    def _tick_sequence(self, n: NodeInfo) -> None:
        i, ch, st = n.index, n.children, self.st
        index = 0
        if st[i] is not R:
            self.mem[i] = 0 if ch else None
            for c in ch:
                if st[c] is not INV:
                    self.stop(c, INV)
        elif n.memory and self.mem[i] is not None:
            index = self.mem[i]
        else:
            self.mem[i] = 0 if ch else None
        if not ch:
            self.mem[i] = None
            self.stop(i, S)
            self.obs[i] = st[i]
            return
        k = index
        while k < len(ch):
            c = ch[k]
            self.tick(c)
            cs = st[c]
            if cs is not S:
                if not n.memory:
                    for c2 in ch[k + 1:]:
                        if st[c2] is not INV:
                            self.stop(c2, INV)
                if cs is not R:
                    self.stop(i, cs)
                else:
                    st[i] = cs
                self.obs[i] = st[i]
                return
            if k + 1 < len(ch):
                self.mem[i] = k + 1
            k += 1
        self.stop(i, S)
        self.obs[i] = st[i]

    # ---- Selector.tick ----
    def _tick_selector(self, n: NodeInfo) -> None:
        i, ch, st = n.index, n.children, self.st
        if st[i] is not R:
            self.mem[i] = 0 if ch else None
        if not ch:
            self.mem[i] = None
            self.stop(i, F)
            self.obs[i] = st[i]
            return
        if n.memory:
            index = self.mem[i]
            for c in ch[:index]:
                if st[c] is not INV:
                    self.stop(c, INV)
        else:
            index = 0
        previous = self.mem[i]
        for k in range(index, len(ch)):
            c = ch[k]
            self.tick(c)
            cs = st[c]
            if cs is R or cs is S:
                self.mem[i] = k
                if previous is None or previous != k:
                    for c2 in ch[k + 1:]:
                        if st[c2] is not INV:
                            self.stop(c2, INV)
                if cs is S:
                    self.stop(i, cs)
                else:
                    st[i] = cs
                self.obs[i] = st[i]
                return
        self.stop(i, F)
        self.mem[i] = len(ch) - 1
        self.obs[i] = st[i]

    # ---- Parallel.tick / Parallel.stop ----
    def _tick_parallel(self, n: NodeInfo) -> None:
        i, ch, st = n.index, n.children, self.st
        if st[i] is not R:
            for c in ch:
                if st[c] is not INV:
                    self.stop(c, INV)
        if not ch:
            self.stop(i, S)
            self.obs[i] = st[i]
            return
        for c in ch:
            if n.synchronise and st[c] is S:
                continue
            self.tick(c)
        new = R
        if any(st[c] is F for c in ch):
            new = F
        elif n.policy is ParallelPolicy.SUCCESS_ON_ALL:
            if all(st[c] is S for c in ch):
                new = S
        elif n.policy is ParallelPolicy.SUCCESS_ON_ONE:
            if any(st[c] is S for c in ch):
                new = S
        elif all(st[c] is S for c in n.selected):
            new = S
        if new is not R:
            self.stop(i, new)
        st[i] = new
        self.obs[i] = new

    def _stop_parallel(self, n: NodeInfo, new: Status) -> None:
        for c in n.children:
            if self.st[c] is R:
                self.stop(c, INV)
        self._stop_composite(n, new)

    # ---- Decorator.tick / Decorator.stop and the decorators' update() ----
    def _tick_decorator(self, n: NodeInfo) -> None:
        i, st = n.index, self.st
        if n.decorator is DecoratorKind.ONE_SHOT and self.mem[i] is not None:
            # OneShot.tick with a final status: Behaviour.tick, the child is not ticked
            new = self.mem[i]
            if new is not R:
                self.stop(i, new)
            st[i] = new
            self.obs[i] = new
            return
        if st[i] is not R and n.decorator.takes_count:
            self.mem[i] = 0  # initialise(): Repeat.success / Retry.failures / ticks = 0
        c = n.children[0]
        self.tick(c)
        new = self._update_decorator(n, st[c])
        if new is not R:
            self.stop(i, new)
        st[i] = new
        self.obs[i] = new

    def _update_decorator(self, n: NodeInfo, cs: Status) -> Status:
        d, i = n.decorator, n.index
        remap = STATUS_REMAP.get(d)  # type: ignore[arg-type]
        if remap is not None:
            return remap.get(cs, cs)
        if d is DecoratorKind.REPEAT:
            if cs is F:
                return F
            if cs is S:
                self.mem[i] += 1
                return S if self.mem[i] == n.count else R
            return R
        if d is DecoratorKind.RETRY:
            if cs is F:
                self.mem[i] += 1
                return R if self.mem[i] < n.count else F
            if cs is R:
                return R
            return S
        if d is DecoratorKind.TIMEOUT:
            # the tick-counted timeout: ticks since initialise(), this one included
            self.mem[i] += 1
            if cs is R and self.mem[i] >= n.count:
                self.stop(n.children[0], INV)
                return F
            return cs
        return cs  # one_shot without a final status passes the child's status through

    def _stop_decorator(self, n: NodeInfo, new: Status) -> None:
        i, c = n.index, n.children[0]
        was_running = self.st[i] is R
        # terminate(new): OneShot records its final status
        if n.decorator is DecoratorKind.ONE_SHOT and self.mem[i] is None \
                and new in ONE_SHOT_ENDS[n.one_shot]:  # type: ignore[index]
            self.mem[i] = new
        if new is INV and was_running:
            self.halted.add(i)
        if new is INV:
            self.stop(c, INV)
        if self.st[c] is R:
            self.stop(c, INV)
        self.st[i] = new
