"""Safety on a `SymTS`: incremental BMC for counterexamples, k-induction for proofs.

A safety problem is a transition system and a *bad* condition over one step's state and
inputs (an invariant's negation, a faulting tick, a deadlock). `SafetyChecker.run(max_k)`
interleaves, for d = 0, 1, 2, ...:

- **BMC at depth d** on one solver that only grows: `init` at step 0, `trans` up to step
  d, and bad at step d behind an activation literal (`act_d -> bad@d`, solved under the
  assumption `act_d`, then retired with `not act_d`; `not bad@d` is kept, which is true of
  every path once the query is unsatisfiable). Satisfiable: a counterexample of d steps.
- **the k-induction step for k = d + 1** on a second growing solver: any path of k steps
  from an arbitrary state (within the variables' domains) on which the first k states are
  good, and bad at step k. Unsatisfiable: proved, with this k (the BMC runs cover the
  base case, depths 0 .. k-1). Satisfiable: if the path visits some state twice, the
  constraint that those two steps differ is added (a *simple-path* constraint, only for
  the pairs seen repeated, which are valid for every longer path too) and the step is
  solved again; a path with no repeated state is a genuine induction counterexample and
  d grows. (k = 0: bad is unsatisfiable in every state.) A step case can be much harder
  than BMC at the same depth, so it is tried only while the step cases have not taken
  more time than the BMC queries, and one step case gets about as long as the BMC queries
  so far before it counts as open (always tried in full at the bound); a skipped k is
  covered by a later, longer step. `run` can be called again to continue from the depth
  reached, with a new deadline (the portfolio in `check.py` does, around PDR).

The domains include the normalisation of py_trees' memory (a current child or a counter
only while its node runs), which holds in every reachable state (`encode.domain_is_invariant`,
checked by the tests on the examples and random missions), so induction starts from fewer
spurious states.

Before a proof is reported it is checked again from scratch with fresh solvers: the base
case as one query (bad at some depth below k) and the step with the simple-path
constraints found. Anything undecided when `max_k` or the time limit is reached is
`unknown` with the depth reached; a bounded search never proves anything.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import z3
from pysmt.exceptions import SolverReturnedUnknownResultError
from pysmt.fnode import FNode

from bt_dsl.verify.symbolic.system import SymTS, Unroller


class Deadline:
    """A wall-clock limit shared by the solver calls of one check."""

    def __init__(self, timeout: float | None):
        self.end = None if timeout is None else time.monotonic() + timeout

    def left(self) -> float | None:
        return None if self.end is None else self.end - time.monotonic()

    def passed(self) -> bool:
        return self.end is not None and time.monotonic() >= self.end


class RecheckFailed(Exception):
    """A proof that a fresh solver does not confirm (never expected; reported as unknown)."""


class TimeLimit(Exception):
    """The time limit struck (or the solver gave up) during a solver call."""


def new_solver(ts: SymTS):
    return ts.env.factory.Solver(name="z3")


def solve(solver, deadline: Deadline, assumptions: list[FNode] | None = None) -> bool:
    """`solver.solve` within what is left of `deadline`; `TimeLimit` when it runs out."""
    left = deadline.left()
    if left is not None:
        if left <= 0:
            raise TimeLimit()
        solver.z3.set("timeout", max(1, int(left * 1000)))
    try:
        return solver.solve(assumptions) if assumptions else solver.solve()
    except SolverReturnedUnknownResultError:
        raise TimeLimit() from None


class ModelReader:
    """Values of terms in a solver's current model, read through z3 directly (pysmt's
    `get_value` converts every answer back into a formula, which is slow for whole paths).
    Values are raw: Python bools, and ints (a bit-vector as its unsigned value)."""

    def __init__(self, solver):
        self.model = solver.z3.model()
        self.convert = solver.converter.convert

    def __call__(self, term: FNode) -> bool | int:
        v = self.model.eval(self.convert(term), model_completion=True)
        if z3.is_true(v):
            return True
        if z3.is_false(v):
            return False
        return v.as_long()


@dataclass
class Witness:
    """A satisfying assignment of an unrolling: `get(term, k)` is term's raw value
    (see `ModelReader`) at step k."""

    depth: int
    get: Callable[[FNode, int], bool | int]


def witness(solver, u: Unroller, depth: int) -> Witness:
    read = ModelReader(solver)
    return Witness(depth, lambda term, k: read(u.at(term, k)))


@dataclass
class SafetyOutcome:
    status: str  # "proved" | "violated" | "unknown"
    k: int | None = None  # the proof's k, or the counterexample's depth
    depth: int = -1  # deepest BMC depth known free of bad states
    witness: Witness | None = None
    reason: str = ""
    pairs: list[tuple[int, int]] = field(default_factory=list)


class SafetyChecker:
    def __init__(self, ts: SymTS, bad: FNode, timeout: float | None = None,
                 deadline: Deadline | None = None, induction: bool = True):
        self.ts = ts
        self.bad = bad
        self.deadline = deadline or Deadline(timeout)
        self.u = Unroller(ts)
        self.induction = induction
        c = ts.c
        self.c = c
        self.base = new_solver(ts)
        self.base.add_assertion(self.u.at(ts.init, 0))
        self.base.add_assertion(self.u.at(ts.domain, 0))
        self.step = new_solver(ts)
        self.step.add_assertion(self.u.at(ts.domain, 0))
        self.pairs: list[tuple[int, int]] = []
        self.depth = -1  # BMC depths 0..depth are free of bad states
        self.k = 0  # the step solver holds a path of k steps (k + 1 states)
        self._acts = 0
        # time spent in BMC and in induction steps: induction is tried at a depth only
        # while it has not taken more time than BMC (plus a little), so that a hard step
        # case never starves the search for counterexamples
        self.bmc_seconds = 0.0
        self.step_seconds = 0.0

    def _act(self) -> FNode:
        self._acts += 1
        return self.ts.env.formula_manager.Symbol(f"act.{self._acts}")

    # ---- one BMC depth
    def bmc(self, d: int) -> Witness | None:
        """Search for bad at depth d (= self.depth + 1)."""
        u, c = self.u, self.c
        assert d == self.depth + 1
        if d > 0:
            self.base.add_assertion(u.trans_at(d - 1))
            self.base.add_assertion(u.at(self.ts.domain, d))
        bad_d = u.at(self.bad, d)
        act = self._act()
        self.base.add_assertion(c.implies(act, bad_d))
        t0 = time.monotonic()
        try:
            if solve(self.base, self.deadline, [act]):
                return witness(self.base, u, d)
        finally:
            self.bmc_seconds += time.monotonic() - t0
        self.base.add_assertion(c.not_(act))
        self.base.add_assertion(c.not_(bad_d))
        self.depth = d
        return None

    # ---- one induction step
    def induction_step(self, k: int, budget: float | None = None) -> bool:
        """Whether the k-induction step holds (k >= self.k: the path is extended to k
        steps). With `budget` (seconds), a step case still open after that long counts as
        not (yet) holding."""
        u, c, ts = self.u, self.c, self.ts
        assert k >= self.k
        while self.k < k:
            j = self.k
            self.step.add_assertion(c.not_(u.at(self.bad, j)))
            self.step.add_assertion(u.trans_at(j))
            self.step.add_assertion(u.at(ts.domain, j + 1))
            self.k = j + 1
        act = self._act()
        self.step.add_assertion(c.implies(act, u.at(self.bad, k)))
        t0 = time.monotonic()
        deadline = self.deadline
        if budget is not None:
            deadline = Deadline(budget)
            if self.deadline.end is not None:
                deadline.end = min(deadline.end, self.deadline.end)  # type: ignore[type-var]
        try:
            while solve(self.step, deadline, [act]):
                pairs = self._repeated(k)
                if not pairs:
                    return False
                for pair in pairs:
                    self.pairs.append(pair)
                    self.step.add_assertion(c.not_(u.same_state(*pair)))
            return True
        except TimeLimit:
            if budget is None or self.deadline.passed():
                raise
            return False
        finally:
            self.step.add_assertion(c.not_(act))
            self.step_seconds += time.monotonic() - t0

    def _repeated(self, k: int) -> list[tuple[int, int]]:
        """Pairs of steps of the step solver's model (0..k) with the same state: each
        step with the latest earlier step it repeats."""
        u = self.u
        ids = self.ts.identity_vars()
        read = ModelReader(self.step)
        last: dict[tuple, int] = {}
        out = []
        for j in range(k + 1):
            key = tuple(read(u.var_at(self.ts.cur[i], j)) for i in ids)
            if key in last:
                out.append((last[key], j))
            last[key] = j
        return out

    # ---- the re-check of a proof
    def recheck(self, k: int) -> bool:
        """Base case and step of a k-induction proof again, with fresh solvers."""
        u, c, ts = self.u, self.c, self.ts
        base = new_solver(ts)
        base.add_assertion(u.at(ts.init, 0))
        for j in range(k):
            base.add_assertion(u.at(ts.domain, j))
            if j > 0:
                base.add_assertion(u.trans_at(j - 1))
        if k > 0:
            base.add_assertion(c.or_(*(u.at(self.bad, j) for j in range(k))))
            if solve(base, self.deadline):
                return False
        step = new_solver(ts)
        for j in range(k + 1):
            step.add_assertion(u.at(ts.domain, j))
        for j in range(k):
            step.add_assertion(u.trans_at(j))
            step.add_assertion(c.not_(u.at(self.bad, j)))
        for a, b in self.pairs:
            if b <= k:
                step.add_assertion(c.not_(u.same_state(a, b)))
        step.add_assertion(u.at(self.bad, k))
        return not solve(step, self.deadline)

    # ---- the whole check
    def run(self, max_k: int, deadline: Deadline | None = None) -> SafetyOutcome:
        """Search (or keep searching, from the depth reached) up to depth and k `max_k`,
        within `deadline` (default: the checker's)."""
        if deadline is not None:
            self.deadline = deadline
        try:
            return self._run(max_k)
        except TimeLimit:
            return SafetyOutcome("unknown", None, self.depth, reason="time limit")
        except RecheckFailed as exc:  # pragma: no cover - a solver or encoding bug
            return SafetyOutcome("unknown", None, self.depth, reason=str(exc))

    def _run(self, max_k: int) -> SafetyOutcome:
        if self.induction and self.depth < 0 and self._prove(0):
            return SafetyOutcome("proved", 0, self.depth, pairs=list(self.pairs))
        for d in range(self.depth + 1, max_k + 1):
            w = self.bmc(d)
            if w is not None:
                return SafetyOutcome("violated", d, self.depth, w)
            if self.induction and d + 1 <= max_k and (self.worth_a_step(d + 1) or d + 1 == max_k) \
                    and self._prove(d + 1, final=d + 1 == max_k):
                return SafetyOutcome("proved", d + 1, self.depth, pairs=list(self.pairs))
            if self.deadline.passed():
                raise TimeLimit()
        return SafetyOutcome("unknown", None, self.depth, reason="bound limit")

    def worth_a_step(self, k: int) -> bool:
        """Whether to try the induction step at k now (see `bmc_seconds`)."""
        return k <= 2 or self.step_seconds <= self.bmc_seconds + 0.5

    def step_budget(self) -> float:
        """The time one step case may take before it counts as open for now."""
        return max(1.0, 2 * self.bmc_seconds - self.step_seconds)

    def _prove(self, k: int, final: bool = False) -> bool:
        if not self.induction_step(k, None if final else self.step_budget()):
            return False
        if not self.recheck(k):  # pragma: no cover - a solver or encoding bug
            raise RecheckFailed(f"the k-induction proof with k = {k} did not re-check with "
                                f"fresh solvers")
        return True
