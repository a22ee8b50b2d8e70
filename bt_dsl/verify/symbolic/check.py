"""The symbolic engines' entry points: one property in, one `PropertyResult` out.

- `check_invariant(m, spec)`: a portfolio on "some reachable state breaks the invariant":
  BMC and k-induction (`safety.py`) up to `FIRST_DEPTH` or a first time slice, then PDR
  (`pdr.py`), then BMC and k-induction again up to the bound. `method` is "bmc" (with the
  counterexample's length), "k-induction" (with the proof's k) or "pdr" (with its frames);
- `check_range(m)`: the built-in `range_ok` (no tick faults), the same portfolio on the
  bad condition "this tick faults"; the counterexample ends with the faulting tick's input;
- `check_deadlock(m)`: a reachable state with no successor (the `assume`s exclude every
  sensing outcome), or no initial state at all;
- `check_ltl(m, spec)`: lasso BMC ("ltl-bmc") for counterexamples; for proofs, first
  (for a safety property) the bad-prefix tableau as an invariant ("k-induction"/"pdr"),
  then liveness-to-safety ("liveness-to-safety"), each by k-induction then PDR;
- `check_fairness(m)`: whether any fair run exists (kind `vacuity`);
- `check_ctl(m, spec)`: `unsupported` (the explicit engine or NuSMV decide CTL).

`bound` is the largest depth searched and the largest k tried; `timeout` (seconds) is the
wall-clock limit of the check. What neither proves nor refutes within them is `unknown`,
with the depth reached (`bound`) and why (`reason`). Every counterexample is replayed in
the interpreter before it is reported (`traces.replay`, `bt_dsl.verify.replay.confirm`);
one that does not replay is reported as `unknown` with the reason, never as a violation.
"""

from __future__ import annotations

import functools
import time
from dataclasses import replace
from itertools import product

from pysmt.fnode import FNode

from bt_dsl.model import BoolType, EnumType, IntType, Mission, Spec, SpecKind
from bt_dsl.verify.formula import FALSE, FormulaError, neg, nnf, split_ltl
from bt_dsl.verify.replay import confirm
from bt_dsl.verify.result import PropertyResult, Verdict, VerifyReport
from bt_dsl.verify.symbolic.encode import SymbolicMission, Unsupported, mission_ts, symbolic_mission
from bt_dsl.verify.symbolic.ltl import LassoBMC, bad_prefix_system, is_cosafety, liveness_to_safety
from bt_dsl.verify.symbolic.pdr import pdr
from bt_dsl.verify.symbolic.safety import Deadline, SafetyChecker, SafetyOutcome, TimeLimit, new_solver, solve
from bt_dsl.verify.symbolic.system import SymTS
from bt_dsl.verify.symbolic.traces import Diverged, first_fault, replay
from bt_dsl.verify.symbolic.values import Encoding

#: the default depth / k limit
DEFAULT_BOUND = 40
#: the faster encoding on the benchmarks (benchmarks/RESULTS.md, "Symbolic engines")
DEFAULT_ENCODING = Encoding.BV
#: BMC and k-induction run alone up to this depth (FIRST_SLICE seconds at most, a quarter
#: of the time limit if that is less) before PDR gets its turn (PDR_SLICE seconds without
#: a limit; with one, 40% of what is left for safety -- BMC still has to find a deep
#: counterexample -- and 75% for LTL, where PDR is what proves)
FIRST_DEPTH = 12
FIRST_SLICE = 3.0
PDR_SLICE = 30.0
#: expand the deadlock check's "for every sensing input" into a conjunction up to this
#: many input combinations; beyond, a quantifier
EXPAND_LIMIT = 256

ENGINE = "bmc"


def _unsupported_as_result(name: str | None, kind: str):
    """Turn `Unsupported` (a mission the encoding does not cover) into an `unsupported`
    result instead of an exception; `name` None: the spec's own name and kind."""
    def wrap(fn):
        @functools.wraps(fn)
        def checked(m: Mission, *args, **kwargs) -> PropertyResult:
            try:
                return fn(m, *args, **kwargs)
            except Unsupported as exc:
                spec = _spec(m, args[0] if args else kwargs["spec"]) if name is None else None
                return PropertyResult(spec.name if spec else name, spec.kind.value if spec else kind,  # type: ignore[arg-type]
                                      Verdict.UNSUPPORTED, ENGINE, None, 0.0, None, _source(m, spec),
                                      f"the symbolic encoding does not cover this mission: {exc}")
        return checked
    return wrap


def _source(m: Mission, spec: Spec | None) -> str:
    line = spec.span.line if spec is not None and spec.span.line else 1
    return f"{m.source}:{line}"


def _spec(m: Mission, spec: Spec | str) -> Spec:
    if isinstance(spec, Spec):
        return spec
    for s in m.specs:
        if s.name == spec:
            return s
    raise KeyError(f"no spec named {spec!r}")


def _sm(m: Mission, encoding) -> SymbolicMission:
    return symbolic_mission(m, encoding or DEFAULT_ENCODING)


def _confirmed(m: Mission, result: PropertyResult) -> PropertyResult:
    """`result` if its counterexample replays and violates its property, else `unknown`."""
    problem = confirm(m, result)
    if problem is None:
        return result
    return replace(result, verdict=Verdict.UNKNOWN, counterexample=None,  # pragma: no cover
                   reason=f"internal: the counterexample did not replay ({problem})")


def _safety_result(m: Mission, sm: SymbolicMission, name: str, kind: str, source: str,
                   out: SafetyOutcome, t0: float, faulting: bool = False, what: str = "") -> PropertyResult:
    elapsed = time.monotonic() - t0
    base = PropertyResult(name, kind, Verdict.UNKNOWN, "k-induction", None, elapsed, None, source)
    if out.status == "proved":
        return replace(base, verdict=Verdict.PROVED, bound=out.k,
                       reason=f"k-induction with k = {out.k}, re-checked with fresh solvers")
    if out.status == "unknown":
        return replace(base, bound=max(out.depth, 0),
                       reason=f"{out.reason}: no counterexample of up to {max(out.depth, 0)} ticks and no "
                              f"k-induction proof up to k = {out.depth + 1}")
    d = out.k
    try:
        cex = replay(sm, out.witness.get, d, faulting=faulting)
    except Diverged as exc:  # pragma: no cover - an encoding bug
        return replace(base, method="bmc", bound=d, reason=f"internal: {exc}")
    if faulting:
        fp = first_fault(sm, out.witness.get, d)
        what = f"tick {d + 1}: {fp.kind.value} fault of '{fp.variable}' in {fp.node}" if fp else what
    res = replace(base, verdict=Verdict.VIOLATED, method="bmc", counterexample=cex,
                  bound=d + 1 if faulting else d, reason=what, time_s=time.monotonic() - t0)
    return _confirmed(m, res)


def _portfolio(m: Mission, sm: SymbolicMission, ts: SymTS, bad: FNode, name: str, kind: str, source: str,
               bound: int | None, timeout: float | None, faulting: bool = False, what: str = "") -> PropertyResult:
    """BMC and k-induction first, PDR if they have not decided, then BMC and k-induction
    again up to the bound (see the module docstring)."""
    t0 = time.monotonic()
    limit = DEFAULT_BOUND if bound is None else bound
    deadline = Deadline(timeout)
    ck = SafetyChecker(ts, bad, deadline=deadline)
    out = ck.run(min(limit, FIRST_DEPTH), _slice(deadline, FIRST_SLICE, 0.25))
    if out.status != "unknown" or deadline.passed():
        return _safety_result(m, sm, name, kind, source, out, t0, faulting, what)
    if bad.is_forall():  # Spacer takes no quantified constraints (a large deadlock check)
        out = ck.run(limit, deadline)
        return _safety_result(m, sm, name, kind, source, out, t0, faulting, what)
    p = pdr(ts, bad, deadline, _budget(deadline, PDR_SLICE, 0.4))
    if p.status == "proved":
        return PropertyResult(name, kind, Verdict.PROVED, "pdr", p.levels, time.monotonic() - t0, None, source,
                              f"PDR (z3 Spacer) with {p.levels} frames; its inductive invariant "
                              f"re-checked with a fresh solver")
    if p.status == "reachable":
        ck.induction = False  # a bad step is reachable: only the counterexample is missing
    out = ck.run(limit, deadline)
    res = _safety_result(m, sm, name, kind, source, out, t0, faulting, what)
    if res.verdict is Verdict.UNKNOWN:
        note = ("PDR finds a bad step reachable, deeper than the bound" if p.status == "reachable"
                else f"PDR: {p.reason}")
        res = replace(res, reason=f"{res.reason}; {note}")
    return res


def _slice(deadline: Deadline, default: float, share: float) -> Deadline:
    """A sub-deadline: `share` of what is left (at most `default` seconds)."""
    left = deadline.left()
    d = Deadline(default if left is None else max(0.5, min(default, left * share)))
    if deadline.end is not None:
        d.end = min(d.end, deadline.end)  # type: ignore[type-var]
    return d


def _budget(deadline: Deadline, default: float, share: float) -> float:
    left = deadline.left()
    return default if left is None else max(0.5, left * share)


@_unsupported_as_result(None, "invariant")
def check_invariant(m: Mission, spec: Spec | str, bound: int | None = None, timeout: float | None = None,
                    encoding: Encoding | str | None = None) -> PropertyResult:
    spec = _spec(m, spec)
    sm = _sm(m, encoding)
    c = sm.c
    p = sm.predicate(spec.formula)
    bad = c.not_(p) if spec.initially else c.and_(sm.started.cur, c.not_(p))
    return _portfolio(m, sm, mission_ts(sm), bad, spec.name, "invariant", _source(m, spec), bound, timeout)


@_unsupported_as_result("range_ok", "invariant")
def check_range(m: Mission, bound: int | None = None, timeout: float | None = None,
                encoding: Encoding | str | None = None) -> PropertyResult:
    """The built-in `range_ok`: no reachable tick assigns out of range, divides by zero or
    picks from an empty range."""
    t0 = time.monotonic()
    sm = _sm(m, encoding)
    if not sm.faults:
        return PropertyResult("range_ok", "invariant", Verdict.PROVED, "k-induction", 0,
                              time.monotonic() - t0, None, _source(m, None),
                              "no statement of the mission can fault")
    res = _portfolio(m, sm, mission_ts(sm), sm.fault, "range_ok", "invariant", _source(m, None), bound,
                     timeout, faulting=True)
    return res


def deadlock_condition(sm: SymbolicMission) -> FNode:
    """A state with no successor: no sensing input gives a faulting or an allowed outcome."""
    c = sm.c
    mgr = sm.env.formula_manager
    vars_ = [iv.var for iv in sm.env_inputs]
    sizes = 1
    for iv in sm.env_inputs:
        sizes *= max(1, len(iv.values))
    if sizes <= EXPAND_LIMIT:
        subst = sm.env.substituter
        cases = []
        ex = sm.ex
        for combo in product(*(iv.values for iv in sm.env_inputs)):
            mapping = {}
            for iv, v in zip(sm.env_inputs, combo):
                mapping[iv.var] = ex.const_of(v, _type_for(sm, iv, v))
            cases.append(c.not_(subst.substitute(sm.env_ok, mapping)))
        return c.and_(*cases)
    bound = {v: mgr.Symbol(f"q.{v.symbol_name()}", v.symbol_type()) for v in vars_}
    body = sm.env.substituter.substitute(c.not_(sm.env_ok), bound)
    return mgr.ForAll(list(bound.values()), body)


def _type_for(sm: SymbolicMission, iv, v):
    """The model type of a candidate value of an input (to build its constant)."""
    if iv.sort.kind == "bool":
        return BoolType()
    if iv.sort.kind == "small":
        return EnumType("_", tuple(iv.values))
    return IntType(v, v)


@_unsupported_as_result("deadlock", "deadlock")
def check_deadlock(m: Mission, bound: int | None = None, timeout: float | None = None,
                   encoding: Encoding | str | None = None) -> PropertyResult:
    t0 = time.monotonic()
    sm = _sm(m, encoding)
    src = _source(m, None)
    ts = mission_ts(sm)
    deadline = Deadline(timeout)
    s = new_solver(ts)
    s.add_assertion(ts.init)
    try:
        if not solve(s, deadline):
            return PropertyResult("deadlock", "deadlock", Verdict.VIOLATED, "bmc", 0,
                                  time.monotonic() - t0, None, src, "no initial state satisfies the assumes")
    except TimeLimit:
        return PropertyResult("deadlock", "deadlock", Verdict.UNKNOWN, "bmc", 0, time.monotonic() - t0,
                              None, src, "time limit")
    if not m.environment.assumes:
        return PropertyResult("deadlock", "deadlock", Verdict.PROVED, "k-induction", 0,
                              time.monotonic() - t0, None, src,
                              "no assume constrains the environment: every state has a successor "
                              "or a faulting tick")
    bad = deadlock_condition(sm)
    left = deadline.left()
    return _portfolio(m, sm, ts, bad, "deadlock", "deadlock", src, bound, left,
                      what="the assumes exclude every environment value from the last state")


@_unsupported_as_result(None, "ltl")
def check_ltl(m: Mission, spec: Spec | str, bound: int | None = None, timeout: float | None = None,
              encoding: Encoding | str | None = None, prove: bool = True) -> PropertyResult:
    t0 = time.monotonic()
    spec = _spec(m, spec)
    source = _source(m, spec)
    try:
        split = split_ltl(spec.formula)
    except FormulaError as exc:
        return PropertyResult(spec.name, "ltl", Verdict.UNSUPPORTED, "ltl-bmc", None, 0.0, None, source, str(exc))
    base = PropertyResult(spec.name, "ltl", Verdict.UNKNOWN, "liveness-to-safety" if prove else "ltl-bmc",
                          None, 0.0, None, source)
    return _ltl(m, _sm(m, encoding), split.formula, split.atoms, base, bound, timeout, prove, t0)


@_unsupported_as_result("fairness", "vacuity")
def check_fairness(m: Mission, bound: int | None = None, timeout: float | None = None,
                   encoding: Encoding | str | None = None) -> PropertyResult:
    """Whether some infinite run meets every `fair` constraint: `violated` (kind
    `vacuity`) when none does, which would make every LTL and CTL spec hold vacuously;
    `proved` with the fair lasso's length when one exists."""
    t0 = time.monotonic()
    base = PropertyResult("fairness", "vacuity", Verdict.UNKNOWN, "liveness-to-safety", None, 0.0, None,
                          _source(m, None))
    # "every fair run satisfies false" holds exactly when there is no fair run
    r = _ltl(m, _sm(m, encoding), FALSE, (), base, bound, timeout, True, t0, confirm_cex=False)
    if r.verdict is Verdict.VIOLATED:
        return replace(r, verdict=Verdict.PROVED, counterexample=None,
                       reason=f"a fair run exists (a lasso of {r.bound} ticks)")
    if r.verdict is Verdict.PROVED:
        return replace(r, verdict=Verdict.VIOLATED,
                       reason="no run from the initial states satisfies every fair constraint: every "
                              "LTL and CTL spec holds vacuously")
    return r


def _ltl(m: Mission, sm: SymbolicMission, formula, atom_exprs, base: PropertyResult, bound, timeout,
         prove: bool, t0: float, confirm_cex: bool = True) -> PropertyResult:
    ts = mission_ts(sm)
    f = nnf(neg(formula))
    atoms = [sm.predicate(a) for a in atom_exprs]
    fair = [sm.predicate(x.expr) for x in m.environment.fairs]
    deadline = Deadline(timeout)
    limit = DEFAULT_BOUND if bound is None else bound
    run = _LtlRun(m, sm, ts, f, atoms, fair, deadline, base, t0)
    run.confirm_cex = confirm_cex
    if prove:
        atoms_next = [sm.predicate(a, use_next=True) for a in atom_exprs]
        if is_cosafety(f):
            run.stages.append(_Stage("safety", bad_prefix_system(ts, f, atoms, atoms_next), deadline))
        run.stages.append(_Stage("liveness-to-safety", liveness_to_safety(ts, f, atoms, atoms_next, fair),
                                 deadline))
    note = ""
    try:
        got = run.search(min(limit, FIRST_DEPTH), _slice(deadline, FIRST_SLICE, 0.25))
        if got is not None:
            return got
        while run.stages and not deadline.passed():
            stage = run.stages[0]
            p = pdr(stage.system.ts, stage.system.bad, deadline, _budget(deadline, PDR_SLICE, 0.75))
            if p.status == "proved":
                return replace(base, verdict=Verdict.PROVED, method=stage.method("pdr"), bound=p.levels,
                               time_s=time.monotonic() - t0,
                               reason=f"{stage.what()}, PDR (z3 Spacer) with {p.levels} frames; its "
                                      f"inductive invariant re-checked with a fresh solver")
            if p.status == "reachable":
                run.stages.pop(0)
                if not run.stages:
                    note = "; PDR finds a violating fair lasso, longer than the bound"
                continue
            break
        got = run.search(limit, deadline)
        if got is not None:
            return got
        why = "bound limit" if run.depth >= limit else "time limit"
    except TimeLimit:
        why = "time limit"
    depth = max(run.depth, 0)
    return replace(base, bound=depth, time_s=time.monotonic() - t0,
                   reason=f"{why}: no lasso counterexample of up to {depth} ticks"
                          + (" and no proof" if prove else "") + note)


class _Stage:
    """One proof attempt of an LTL check: a safety problem and its k-induction."""

    def __init__(self, kind: str, system, deadline: Deadline):
        self.kind = kind  # "safety" (no bad prefix) or "liveness-to-safety"
        self.system = system
        self.checker = SafetyChecker(system.ts, system.bad, deadline=deadline)

    def method(self, engine: str) -> str:
        return "liveness-to-safety" if self.kind == "liveness-to-safety" else engine

    def what(self) -> str:
        if self.kind == "liveness-to-safety":
            return "liveness-to-safety"
        return "a safety property: no finite bad prefix is reachable (tableau of the negation)"


class _LtlRun:
    """The interleaved search of one LTL check: lassos of growing length (linear
    encoding) and, while a proof is wanted, the k-induction of the first proof stage at
    the same depths (the bad-prefix system for a safety property, which gives way to
    liveness-to-safety if a bad prefix is reachable; else liveness-to-safety)."""

    def __init__(self, m, sm, ts, f, atoms, fair, deadline, base, t0):
        self.m, self.sm, self.base, self.t0 = m, sm, base, t0
        self.lasso = LassoBMC(ts, f, atoms, fair, deadline)
        self.outer = deadline
        self.confirm_cex = True
        self.stages: list[_Stage] = []
        self.depth = -1

    def _proved(self, stage: _Stage, k: int) -> PropertyResult:
        return replace(self.base, verdict=Verdict.PROVED, method=stage.method("k-induction"), bound=k,
                       time_s=time.monotonic() - self.t0,
                       reason=f"{stage.what()}, k-induction with k = {k}, re-checked with fresh solvers")

    def search(self, upto: int, dl: Deadline) -> PropertyResult | None:
        """Depths depth+1 .. upto within `dl`; a verdict, or None. Raises `TimeLimit`."""
        base, t0 = self.base, self.t0
        self.lasso.deadline = dl
        try:
            for d in range(self.depth + 1, upto + 1):
                w = self.lasso.check(d)
                if w is not None:
                    return self._violated(w, d)
                self.depth = d
                while self.stages:
                    stage = self.stages[0]
                    proof = stage.checker
                    proof.deadline = dl
                    if proof.depth < 0 and proof.k == 0 and not getattr(stage, "tried0", False):
                        stage.tried0 = True  # type: ignore[attr-defined]
                        if proof.induction_step(0, proof.step_budget()) and proof.recheck(0):
                            return self._proved(stage, 0)
                    reachable = False
                    while proof.depth < d:
                        if proof.bmc(proof.depth + 1) is not None:
                            reachable = True
                            break
                    if not reachable:
                        break
                    if stage.kind == "liveness-to-safety":
                        # a lasso of the tableau product is one of the plain encoding too, at
                        # this depth or before: a disagreement is a bug, reported as such
                        return replace(base, bound=d, time_s=time.monotonic() - t0,  # pragma: no cover
                                       reason="internal: liveness-to-safety found a lasso the "
                                              "linear encoding did not")
                    self.stages.pop(0)  # a bad prefix exists: decide on fair infinite runs instead
                if not self.stages:
                    continue
                stage = self.stages[0]
                proof = stage.checker
                k = d + 1
                if k <= upto and proof.k <= k and (proof.worth_a_step(k) or k == upto) \
                        and proof.induction_step(k, None if k == upto else proof.step_budget()):
                    if not proof.recheck(k):  # pragma: no cover - a solver or encoding bug
                        return replace(base, bound=d, time_s=time.monotonic() - t0,
                                       reason="internal: the k-induction proof did not re-check")
                    return self._proved(stage, k)
                if dl.passed():
                    raise TimeLimit()
        except TimeLimit:
            # a solver stopped by the check's own limit may return a hair before the clock
            # says it passed: that is the check's time limit, not the end of a slice
            if dl is self.outer or self.outer.passed():
                raise
            return None  # the slice is over, not the check
        return None

    def _violated(self, w, d: int) -> PropertyResult:
        base, t0 = self.base, self.t0
        j = self.lasso.loop_start(w)
        try:
            cex = replay(self.sm, w.get, d, loop_start=j)
        except Diverged as exc:  # pragma: no cover - an encoding bug
            return replace(base, method="ltl-bmc", bound=d, reason=f"internal: {exc}",
                           time_s=time.monotonic() - t0)
        res = replace(base, verdict=Verdict.VIOLATED, method="ltl-bmc",
                      bound=d, counterexample=cex, time_s=time.monotonic() - t0)
        return _confirmed(self.m, res) if self.confirm_cex else res


def check_ctl(m: Mission, spec: Spec | str, bound: int | None = None, timeout: float | None = None,
              encoding: Encoding | str | None = None) -> PropertyResult:
    spec = _spec(m, spec)
    return PropertyResult(spec.name, "ctl", Verdict.UNSUPPORTED, "bmc", None, 0.0, None, _source(m, spec),
                          "the symbolic engines do not check CTL: use --engine explicit (or bundled) "
                          "or --engine nusmv")


def check_spec(m: Mission, spec: Spec | str, bound: int | None = None, timeout: float | None = None,
               encoding: Encoding | str | None = None) -> PropertyResult:
    spec = _spec(m, spec)
    fn = {SpecKind.INVARIANT: check_invariant, SpecKind.LTL: check_ltl, SpecKind.CTL: check_ctl}[spec.kind]
    return fn(m, spec, bound, timeout, encoding)


def verify_symbolic(m: Mission, only: list[str] | None = None, bound: int | None = None,
                    timeout: float | None = None, encoding: Encoding | str | None = None,
                    progress=None) -> VerifyReport:
    """Every spec of `m` (or the `only` named ones) and `range_ok` with the symbolic
    engines; `deadlock` and `fairness` (vacuity) as the explicit engine reports them, only
    when violated. `timeout` is for the whole report: each property gets an equal share of
    what is left when its turn comes (so time a quick one leaves goes to the later ones)."""

    def want(name: str) -> bool:
        return only is None or name in only

    jobs: list[tuple[str, object]] = []
    if want("deadlock"):
        jobs.append(("deadlock", lambda t: check_deadlock(m, bound, t, encoding)))
    if want("range_ok"):
        jobs.append(("range_ok", lambda t: check_range(m, bound, t, encoding)))
    if m.environment.fairs and want("fairness"):
        jobs.append(("fairness", lambda t: check_fairness(m, bound, t, encoding)))
    for spec in m.specs:
        if want(spec.name):
            jobs.append((spec.name, lambda t, spec=spec: check_spec(m, spec, bound, t, encoding)))
    end = None if timeout is None else time.monotonic() + timeout
    results: list[PropertyResult] = []
    for n, (name, job) in enumerate(jobs):
        if progress is not None:
            progress(f"{name} ({n + 1}/{len(jobs)})")
        share = None if end is None else max(0.0, end - time.monotonic()) / (len(jobs) - n)
        r = job(share)  # type: ignore[operator]
        if name in ("deadlock", "fairness") and r.verdict is not Verdict.VIOLATED:
            continue
        results.append(r)
    return VerifyReport(m.name, ENGINE, tuple(results))
