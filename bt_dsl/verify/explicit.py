"""The explicit-state engine: invariants, deadlocks, LTL and CTL on a reachable graph.

Semantics (the same as NuSMV's on a total model; see docs/verification.md):
- State 0 is an initial state. Invariants hold in every reachable state (all states reached
  by one step or more, and the initial states too when `initially`); a counterexample is a
  shortest path (BFS) to a violating state.
- LTL and CTL quantify over infinite paths only, and with `fair` constraints (justice)
  over fair paths only: paths that visit every fair predicate infinitely often. A state
  from which no fair path starts satisfies every universal property and no existential
  one; only fair initial states are checked (NuSMV does the same: it checks the fair
  initial states). Finite paths that end in a deadlock are thus ignored by LTL and CTL;
  deadlocks are reported on their own, with a path to one.
- LTL: the negated formula becomes a generalized Büchi automaton (`buchi.py`); the product
  with the graph is searched for a reachable SCC that contains a cycle, meets every
  acceptance set and every fair predicate (Tarjan, iterative); the counterexample is a
  lasso: a shortest prefix to the SCC and a loop through it.
- CTL: fixpoint labelling (EX, EU by backward search, fair EG by SCCs of the restricted
  graph), the universal operators by duality; the counterexample is a witness of the
  negation where it is cheap (a finite path for EX/EU, a lasso for EG, chained through
  nested existential operators).

Paths are state numbers of the graph (`graph.StateGraph`); `Lasso.loop_start` is the index
the last state steps back to.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable, Sequence

from bt_dsl.model.expr import Expr
from bt_dsl.verify.buchi import ltl_to_gba
from bt_dsl.verify.formula import Formula, Op, neg, split_ctl, split_ltl
from bt_dsl.verify.graph import StateGraph, explore, input_for_edge
from bt_dsl.verify.scc import is_nontrivial, tarjan
from bt_dsl.verify.ts import Input, State, TransitionSystem

Bits = bytearray


@dataclass(frozen=True)
class Lasso:
    """A path of graph states; with `loop_start`, its last state steps back to that index
    and the run repeats `states[loop_start:]` forever."""

    states: tuple[int, ...]
    loop_start: int | None = None


@dataclass(frozen=True)
class Finding:
    """The answer of one check: whether the property holds, and a counterexample if not."""

    holds: bool
    path: Lasso | None = None


# ------------------------------------------------------------------------------ safety


def check_invariant(g: StateGraph, ok: Bits, initially: bool) -> Finding:
    """`ok[s]` is the invariant's value in state s. Shortest counterexample (BFS order)."""
    best: int | None = None
    initial_bad = False
    for i in range(g.size):
        if not ok[i]:
            if g.depth[i] > 0 or initially:
                best = i
                break
            initial_bad = True
    if initial_bad:
        # a violating initial state counts only if a step reaches it again: search for the
        # shortest such path, and compare with the shortest path to a deeper violation
        alt = _shortest_nonempty_path(g, ok)
        if alt is not None and (best is None or len(alt) - 1 < g.depth[best]):
            return Finding(False, Lasso(tuple(alt)))
    if best is None:
        return Finding(True)
    return Finding(False, Lasso(tuple(g.path_to(best))))


def _shortest_nonempty_path(g: StateGraph, ok: Bits) -> list[int] | None:
    """A shortest path of at least one step from an initial state to a state with not ok."""
    parent: dict[int, int] = {}
    queue: deque[int] = deque()
    for s in g.initial:
        for t in _succ(g, s):
            if t not in parent:
                parent[t] = -1 - s  # negative: its parent is the initial state s
                queue.append(t)
    while queue:
        v = queue.popleft()
        if not ok[v]:
            path = [v]
            while parent[path[-1]] >= 0:
                path.append(parent[path[-1]])
            path.append(-1 - parent[path[-1]])
            path.reverse()
            return path
        for t in _succ(g, v):
            if t not in parent:
                parent[t] = v
                queue.append(t)
    return None


def _succ(g: StateGraph, s: int) -> tuple[int, ...]:
    return g.succ[s] if s < len(g.succ) else ()


def find_deadlock(g: StateGraph) -> Finding:
    """A shortest path to a state with no successor at all (failing steps count as steps)."""
    for i in range(g.explored):
        if not g.succ[i] and i not in g.error_sources:
            return Finding(False, Lasso(tuple(g.path_to(i))))
    return Finding(True)


# ------------------------------------------------------------------------------ fairness


def _fair_scc_nodes(
    n: int,
    roots: Sequence[int],
    succ: Callable[[int], Sequence[int]],
    fair: Sequence[Bits],
) -> Bits:
    """Nodes in nontrivial SCCs (of the graph `succ` restricts to) meeting every fair set."""
    out = bytearray(n)
    for comp in tarjan(n, roots, succ):
        if not is_nontrivial(comp, succ):
            continue
        if all(any(f[v] for v in comp) for f in fair):
            for v in comp:
                out[v] = 1
    return out


def _backward_closure(g: StateGraph, seeds: Bits, within: Bits) -> Bits:
    """States of `within` with a path inside `within` to a seed (seeds included)."""
    out = bytearray(seeds)
    queue = deque(i for i in range(g.size) if seeds[i])
    pred = g.pred
    while queue:
        v = queue.popleft()
        for p in pred[v]:
            if not out[p] and within[p]:
                out[p] = 1
                queue.append(p)
    return out


def fair_eg(g: StateGraph, a: Bits, fair: Sequence[Bits]) -> Bits:
    """EG a under justice `fair`: an infinite path of a-states visiting each fair set
    infinitely often starts here."""
    succ = g.succ

    def restricted(v: int) -> list[int]:
        return [t for t in succ[v] if a[t]]

    roots = [i for i in range(g.size) if a[i]]
    seeds = _fair_scc_nodes(g.size, roots, restricted, fair)
    return _backward_closure(g, seeds, a)


_FIRST = -1  # parent marker of the first BFS layer when a path must take at least one step


def _bfs_path(
    sources: Sequence[int],
    succ: Callable[[int], Sequence[int]],
    goal: Callable[[int], bool],
    allowed: Callable[[int], bool] = lambda v: True,
    min_steps: int = 0,
) -> list[int] | None:
    """A shortest path from a source to a goal node, expanding allowed nodes only, of at
    least `min_steps` (0 or 1) steps."""
    parent: dict[int, int | None] = {}
    origin: dict[int, int] = {}
    queue: deque[int] = deque()
    for s in sources:
        if min_steps == 0:
            if s not in parent:
                parent[s] = None
                queue.append(s)
        else:
            for t in succ(s):
                if t not in parent and (allowed(t) or goal(t)):
                    parent[t] = _FIRST
                    origin[t] = s
                    queue.append(t)
    while queue:
        v = queue.popleft()
        if goal(v):
            path = [v]
            while True:
                p = parent[path[-1]]
                if p is None:
                    break
                if p == _FIRST:
                    path.append(origin[path[-1]])
                    break
                path.append(p)
            path.reverse()
            return path
        if not allowed(v):
            continue
        for t in succ(v):
            if t not in parent:
                parent[t] = v
                queue.append(t)
    return None


def _cycle_through(
    entry: int,
    comp: set[int],
    succ: Callable[[int], Sequence[int]],
    targets: Sequence[Callable[[int], bool]],
) -> list[int]:
    """A cycle inside SCC `comp` from `entry` back to it, through a node of each target set.
    Returned without the final repetition of `entry`: [entry, ..., last]."""
    inside = comp.__contains__
    cycle = [entry]
    cur = entry
    for goal in targets:
        if goal(cur):
            continue
        seg = _bfs_path([cur], succ, lambda v, goal=goal: v in comp and goal(v), inside)
        assert seg is not None, "an SCC reaches each of its nodes"
        cycle.extend(seg[1:])
        cur = seg[-1]
    back = _bfs_path([cur], succ, lambda v: v == entry, inside, min_steps=1)
    assert back is not None, "an SCC node reaches the SCC's entry"
    cycle.extend(back[1:-1])
    return cycle


# ------------------------------------------------------------------------------ LTL


def check_ltl(g: StateGraph, f: Formula, atoms: Sequence[Bits], fair: Sequence[Bits],
              shorten: bool = True) -> Finding:
    """Whether every fair infinite path from an initial state satisfies LTL formula `f`
    (`atoms[i][s]`: atom i in state s). Needs a complete graph."""
    gba = ltl_to_gba(neg(f))
    nq = gba.size
    n = g.size
    if nq == 0 or not gba.initial:
        return Finding(True)
    masks = [0] * n
    for i, bits in enumerate(atoms):
        b = 1 << i
        for s in range(n):
            if bits[s]:
                masks[s] |= b
    pos, negm = gba.pos, gba.neg
    gsucc, qsucc = g.succ, gba.succ

    def ok(q: int, s: int) -> bool:
        m = masks[s]
        return (m & pos[q]) == pos[q] and not (m & negm[q])

    cache: dict[int, list[int]] = {}

    def succ(v: int) -> list[int]:
        out = cache.get(v)
        if out is None:
            s, q = divmod(v, nq)
            out = [t * nq + r for t in gsucc[s] for r in qsucc[q] if ok(r, t)]
            cache[v] = out
        return out

    roots = [s * nq + q for s in g.initial for q in gba.initial if ok(q, s)]
    acc = gba.acceptance
    for comp in tarjan(n * nq, roots, succ):
        if not is_nontrivial(comp, succ):
            _cache_drop(cache, comp)
            continue
        if not all(any(v % nq in a for v in comp) for a in acc):
            _cache_drop(cache, comp)
            continue
        if not all(any(fb[v // nq] for v in comp) for fb in fair):
            _cache_drop(cache, comp)
            continue
        members = set(comp)
        prefix = _bfs_path(roots, succ, members.__contains__)
        assert prefix is not None
        entry = prefix[-1]
        targets: list[Callable[[int], bool]] = [
            (lambda v, a=a: v % nq in a) for a in acc
        ] + [(lambda v, fb=fb: bool(fb[v // nq])) for fb in fair]
        loop = _cycle_through(entry, members, succ, targets)
        path = prefix[:-1] + loop
        lasso = Lasso(tuple(v // nq for v in path), len(prefix) - 1)
        return Finding(False, _shorten_lasso(f, atoms, fair, lasso) if shorten else lasso)
    return Finding(True)


def _lasso_violates(f: Formula, atoms: Sequence[Bits], fair: Sequence[Bits], lasso: Lasso) -> bool:
    """Whether the single run `lasso` is fair and violates `f` (the engine on a 1-path graph)."""
    m = len(lasso.states)
    g = StateGraph(states=list(range(m)), initial=[0],
                   succ=[(i + 1,) for i in range(m - 1)] + [(lasso.loop_start,)])
    pick = lasso.states
    return not check_ltl(g, f, [bytearray(a[s] for s in pick) for a in atoms],
                         [bytearray(b[s] for s in pick) for b in fair], shorten=False).holds


def _shorten_lasso(f: Formula, atoms: Sequence[Bits], fair: Sequence[Bits], lasso: Lasso) -> Lasso:
    """Cut the lasso at its first repeated state while it still violates `f`: the product
    search may walk the model's loop more than once to satisfy the automaton."""
    while True:
        seen: dict[int, int] = {}
        cut = None
        for j, s in enumerate(lasso.states):
            if s in seen:
                cut = Lasso(lasso.states[:j], seen[s])
                break
            seen[s] = j
        if cut is None or not _lasso_violates(f, atoms, fair, cut):
            return lasso
        lasso = cut


def _cache_drop(cache: dict[int, list[int]], comp: list[int]) -> None:
    """Finished SCCs are never entered again by Tarjan: their successor lists can go."""
    for v in comp:
        cache.pop(v, None)


# ------------------------------------------------------------------------------ CTL


class CtlLabeller:
    """Sets of states (bytearrays) satisfying CTL formulas, under justice constraints."""

    def __init__(self, g: StateGraph, atoms: Sequence[Bits], fair: Sequence[Bits]):
        self.g = g
        self.atoms = atoms
        self.fairsets = fair
        self.memo: dict[Formula, Bits] = {}
        self.fair = fair_eg(g, bytearray(b"\x01" * g.size), fair)

    def sat(self, f: Formula) -> Bits:
        got = self.memo.get(f)
        if got is None:
            got = self._sat(f)
            self.memo[f] = got
        return got

    def _sat(self, f: Formula) -> Bits:
        n = self.g.size
        op = f.op
        if op is Op.TRUE:
            return bytearray(b"\x01" * n)
        if op is Op.FALSE:
            return bytearray(n)
        if op is Op.ATOM:
            return bytearray(self.atoms[f.atom])
        if op is Op.NOT:
            a = self.sat(f.args[0])
            return bytearray(1 - x for x in a)
        if op is Op.AND:
            a, b = self.sat(f.args[0]), self.sat(f.args[1])
            return bytearray(x & y for x, y in zip(a, b))
        if op is Op.OR:
            a, b = self.sat(f.args[0]), self.sat(f.args[1])
            return bytearray(x | y for x, y in zip(a, b))
        if op is Op.EX:
            a = self.sat(f.args[0])
            fair, succ = self.fair, self.g.succ
            return bytearray(any(a[t] and fair[t] for t in succ[s]) for s in range(n))
        if op is Op.EU:
            a, b = self.sat(f.args[0]), self.sat(f.args[1])
            seeds = bytearray(x & y for x, y in zip(b, self.fair))
            return _backward_closure(self.g, seeds, a)
        if op is Op.EG:
            return fair_eg(self.g, self.sat(f.args[0]), self.fairsets)
        raise ValueError(f"not a CTL operator: {op}")

    # ---- witnesses

    def witness(self, f: Formula, s: int) -> Lasso:
        """A path from `s` showing why `s` satisfies `f` (just `[s]` where none is cheap)."""
        path, loop = self._witness(f, s)
        return Lasso(tuple(path), loop)

    def _witness(self, f: Formula, s: int) -> tuple[list[int], int | None]:
        op = f.op
        g = self.g
        if op is Op.NOT and f.args[0].op in (Op.AND, Op.OR, Op.NOT):
            inner = f.args[0]
            if inner.op is Op.NOT:
                return self._witness(inner.args[0], s)
            parts = [neg(x) for x in inner.args]
            return self._witness(Formula(Op.OR if inner.op is Op.AND else Op.AND, tuple(parts)), s)
        if op is Op.OR:
            for part in f.args:
                if self.sat(part)[s] and part.op in (Op.EX, Op.EU, Op.EG, Op.OR, Op.AND, Op.NOT):
                    return self._witness(part, s)
            return [s], None
        if op is Op.AND:
            for part in f.args:
                if part.op in (Op.EX, Op.EU, Op.EG):
                    return self._witness(part, s)
            return [s], None
        if op is Op.EX:
            a, fair = self.sat(f.args[0]), self.fair
            t = next(t for t in g.succ[s] if a[t] and fair[t])
            rest, loop = self._witness(f.args[0], t)
            return [s] + rest, None if loop is None else loop + 1
        if op is Op.EU:
            a, b, fair = self.sat(f.args[0]), self.sat(f.args[1]), self.fair
            path = _bfs_path([s], lambda v: g.succ[v], lambda v: bool(b[v] and fair[v]),
                             lambda v: bool(a[v] or (b[v] and fair[v])))
            assert path is not None
            rest, loop = self._witness(f.args[1], path[-1])
            off = len(path) - 1
            return path[:-1] + rest, None if loop is None else loop + off
        if op is Op.EG:
            a = self.sat(f.args[0])
            eg = self.sat(f)
            lasso = fair_lasso(g, [s], eg, self.fairsets)
            assert lasso is not None and all(a[v] for v in lasso.states)
            return list(lasso.states), lasso.loop_start
        return [s], None


def fair_lasso(g: StateGraph, sources: Sequence[int], within: Bits, fair: Sequence[Bits]) -> Lasso | None:
    """A lasso from a source, inside `within`, whose loop meets every fair set."""
    def succ(v: int) -> list[int]:
        return [t for t in g.succ[v] if within[t]]

    roots = [s for s in sources if within[s]]
    for comp in tarjan(g.size, roots, succ):
        if not is_nontrivial(comp, succ) or not all(any(f[v] for v in comp) for f in fair):
            continue
        members = set(comp)
        prefix = _bfs_path(roots, succ, members.__contains__)
        assert prefix is not None
        loop = _cycle_through(prefix[-1], members, succ, [(lambda v, f=f: bool(f[v])) for f in fair])
        return Lasso(tuple(prefix[:-1] + loop), len(prefix) - 1)
    return None


def check_ctl(g: StateGraph, f: Formula, atoms: Sequence[Bits], fair: Sequence[Bits]) -> Finding:
    """Whether every fair initial state satisfies CTL formula `f`. Needs a complete graph."""
    lab = CtlLabeller(g, atoms, fair)
    sat = lab.sat(f)
    for s in g.initial:
        if lab.fair[s] and not sat[s]:
            return Finding(False, lab.witness(neg(f), s))
    return Finding(True)


# ------------------------------------------------------------------------------ facade


class ExplicitChecker:
    """Explores a transition system once and answers any number of properties on it.

    Atoms and fair predicates are model expressions, evaluated once per state and cached.
    """

    def __init__(self, ts: TransitionSystem, fairness: Sequence[Expr] = (),
                 max_states: int | None = None, deadline: float | None = None,
                 max_depth: int | None = None, progress=None):
        self.ts = ts
        self.fairness = tuple(fairness)
        self.graph = explore(ts, max_states=max_states, deadline=deadline, max_depth=max_depth,
                             progress=progress)
        self._bits: dict[Expr, Bits] = {}

    @property
    def complete(self) -> bool:
        return self.graph.complete

    def bits(self, expr: Expr) -> Bits:
        got = self._bits.get(expr)
        if got is None:
            pred = self.ts.predicate(expr)
            got = bytearray(1 if pred(s) else 0 for s in self.graph.states)
            self._bits[expr] = got
        return got

    @property
    def fair(self) -> list[Bits]:
        return [self.bits(f) for f in self.fairness]

    def invariant(self, expr: Expr, initially: bool = False) -> Finding:
        """Complete graphs decide; on a partial graph only a violation is conclusive."""
        return check_invariant(self.graph, self.bits(expr), initially)

    def deadlock(self) -> Finding:
        return find_deadlock(self.graph)

    def ltl(self, expr: Expr) -> Finding:
        split = split_ltl(expr)
        return check_ltl(self.graph, split.formula, [self.bits(a) for a in split.atoms], self.fair)

    def ctl(self, expr: Expr) -> Finding:
        split = split_ctl(expr)
        return check_ctl(self.graph, split.formula, [self.bits(a) for a in split.atoms], self.fair)

    def has_fair_run(self) -> bool:
        """Whether some fair infinite path starts in an initial state."""
        lab = CtlLabeller(self.graph, [], self.fair)
        return any(lab.fair[s] for s in self.graph.initial)

    def steps(self, path: Lasso) -> "Steps":
        """The inputs along `path`: the initial one, one per step, and for a lasso the
        input of the step from the last state back to `loop_start`."""
        g, ts = self.graph, self.ts
        states = path.states
        inputs = [input_for_edge(ts, g, a, b) for a, b in zip(states, states[1:])]
        closing = None
        if path.loop_start is not None:
            closing = input_for_edge(ts, g, states[-1], states[path.loop_start])
        return Steps(tuple(g.states[s] for s in states), g.initial_inputs[states[0]],
                     tuple(inputs), closing, path.loop_start)


@dataclass(frozen=True)
class Steps:
    """A path of the transition system with the inputs that drive it."""

    states: tuple[State, ...]
    initial_input: Input
    inputs: tuple[Input, ...]
    closing_input: Input | None = None
    loop_start: int | None = None
