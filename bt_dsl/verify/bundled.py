"""The bundled model checker: a mission's specs checked with no external tool.

`verify_bundled(mission, engine=...)` explores the reachable states once with the compiled
successor function (`compiled.py`; the interpreter itself for anything the compiler
refuses) and decides every spec on that graph (`explicit.py`):

- `invariant`: proved, or violated with a shortest counterexample (BFS);
- `ltl`: proved, or violated with a lasso (`loop_start` set);
- `ctl`: proved, or violated with a witness of the negation where one is cheap;
- built-ins, reported like the NuSMV path does: `range_ok` (kind `invariant`: no tick
  assigns outside a declared range, divides by zero or picks from an empty range; a
  counterexample ends with the input of the failing tick), `deadlock` (only when one is
  reachable, or no initial state exists: the `assume`s exclude every successor), and
  `fairness` (kind `vacuity`, only when the `fair` constraints exclude every infinite run,
  which would make every LTL and CTL spec hold vacuously).

When the reachable space is larger than `max_states` (or the time limit strikes), the
exploration stops: an invariant violation found by then is still a shortest
counterexample; every other property is `unknown` with the depth explored completely.
Nothing here reports `proved` without a complete exploration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from bt_dsl.interp.state import State, observation
from bt_dsl.model import Mission, Spec, SpecKind
from bt_dsl.verify.compiled import CompiledMission, Unsupported
from bt_dsl.verify.explicit import ExplicitChecker, Finding, Lasso
from bt_dsl.verify.formula import FormulaError
from bt_dsl.verify.graph import ErrorStep
from bt_dsl.verify.mission_ts import InterpreterTS
from bt_dsl.verify.result import Counterexample, PropertyResult, Verdict, VerifyReport

#: explore at most this many states before giving up on the explicit engine: it explores
#: 11,000-15,000 states/s at about 1 KB per state (benchmarks/RESULTS.md), so the limit
#: means some 40 s and under 1 GB before the symbolic engines take over
DEFAULT_MAX_STATES = 500_000


@dataclass(frozen=True)
class _Ctx:
    m: Mission
    checker: ExplicitChecker
    decode: object  # compiled state -> interpreter State

    def state(self, s) -> State:
        return self.decode(s)  # type: ignore[operator]


def _source(m: Mission, spec: Spec | None) -> str:
    line = spec.span.line if spec is not None and spec.span.line else 1
    return f"{m.source}:{line}"


def make_system(m: Mission):
    """The fastest transition system for `m`: compiled, or the interpreter as a fallback."""
    try:
        cm = CompiledMission(m)
        return cm, cm.decode, "explicit"
    except Unsupported:
        return InterpreterTS(m), (lambda s: s), "explicit-interp"


def counterexample(ctx: _Ctx, path: Lasso, failing: ErrorStep | None = None) -> Counterexample:
    """The path as output-trace lines (states 0..n) and the input trace that replays it; a
    failing step's input is appended as tick n+1 (that tick raises the fault)."""
    steps = ctx.checker.steps(path)
    m = ctx.m
    observe = getattr(ctx.checker.ts, "observation", None)
    if observe is not None:
        ticks = tuple(observe(s, k) for k, s in enumerate(steps.states))
    else:
        ticks = tuple(observation(m, ctx.state(s), k) for k, s in enumerate(steps.states))
    states = steps.states
    inputs: list[dict] = []
    init = (steps.initial_input or {}).get("init") or {}
    if init:
        inputs.append({"tick": 0, "init": init})
    for k, inp in enumerate(steps.inputs, start=1):
        inputs.append({"tick": k, "env": inp["env"], "choices": inp["choices"]})
    if failing is not None:
        ts = ctx.checker.ts
        render = getattr(ts, "render_input", None)
        src = ctx.checker.graph.states[failing.source]
        inp = render(src, failing.input) if render is not None else failing.input
        inputs.append({"tick": len(states), "env": inp["env"], "choices": inp["choices"]})
    return Counterexample(ticks, path.loop_start, tuple(inputs))


def verify_bundled(m: Mission, engine: str = "bundled", only: list[str] | None = None,
                   timeout: float | None = None, max_states: int | None = DEFAULT_MAX_STATES,
                   max_depth: int | None = None, progress=None) -> VerifyReport:
    """Check every spec of `m` (or the `only` named ones) with the explicit-state engine;
    `max_depth` bounds the exploration to that many ticks (a bounded search);
    `progress(text)` hears what is being done (`bt_dsl.cli.progress`)."""
    say = progress or (lambda text: None)
    specs = list(m.specs)
    if only is not None:
        names = {s.name for s in specs} | {"range_ok", "deadlock", "fairness"}
        unknown = sorted(set(only) - names)
        if unknown:
            raise KeyError(f"no spec named {', '.join(repr(u) for u in unknown)}; "
                           f"specs: {', '.join(s.name for s in specs)}")
        specs = [s for s in specs if s.name in only]
    start = time.monotonic()
    deadline = start + timeout if timeout is not None else None
    ts, decode, method = make_system(m)
    checker = ExplicitChecker(ts, [f.expr for f in m.environment.fairs], max_states=max_states,
                              deadline=deadline, max_depth=max_depth, progress=progress)
    g = checker.graph
    ctx = _Ctx(m, checker, decode)
    explore_s = time.monotonic() - start
    complete = g.complete
    results: list[PropertyResult] = []
    src = _source(m, None)

    def unknown(name: str, kind: str, source: str) -> PropertyResult:
        return PropertyResult(name, kind, Verdict.UNKNOWN, method, g.complete_depth, 0.0, None, source,
                              f"{g.stopped}: every path of up to {g.complete_depth} ticks explored",
                              states=g.size)

    # ---- built-ins
    want = (lambda name: only is None or name in only)
    if want("deadlock"):
        if not g.initial:
            results.append(PropertyResult("deadlock", "deadlock", Verdict.VIOLATED, method, 0, explore_s,
                                          None, src, "no initial state satisfies the assumes", states=0))
        else:
            dl = checker.deadlock()
            if not dl.holds:
                cex = counterexample(ctx, dl.path)
                results.append(PropertyResult(
                    "deadlock", "deadlock", Verdict.VIOLATED, method, len(cex.ticks) - 1, explore_s, cex,
                    src, "the assumes exclude every environment value from the last state", states=g.size))
    if want("range_ok"):
        t0 = time.monotonic()
        if g.errors:
            first = min(g.errors.values(), key=lambda e: (g.depth[e.source], e.source))
            cex = counterexample(ctx, Lasso(tuple(g.path_to(first.source))), first)
            others = len(g.errors) - 1
            reason = f"tick {len(cex.ticks)}: {first.error.message}" + (
                f" (and {others} other faulting variable{'s' if others > 1 else ''})" if others else "")
            results.append(PropertyResult("range_ok", "invariant", Verdict.VIOLATED, method, len(cex.ticks),
                                          time.monotonic() - t0, cex, src, reason, states=g.size))
        elif complete:
            results.append(PropertyResult("range_ok", "invariant", Verdict.PROVED, method, None,
                                          explore_s, None, src, "no reachable tick faults", states=g.size))
        else:
            results.append(unknown("range_ok", "invariant", src))
    if complete and g.initial and m.environment.fairs and want("fairness") and not checker.has_fair_run():
        results.append(PropertyResult(
            "fairness", "vacuity", Verdict.VIOLATED, method, None, 0.0, None, _source(m, None),
            "no run from the initial states satisfies every fair constraint: every LTL and CTL "
            "spec holds vacuously", states=g.size))

    # ---- the specs
    for n, spec in enumerate(specs, start=1):
        say(f"{spec.name} ({n}/{len(specs)}, {g.size:,} states)")
        t0 = time.monotonic()
        kind = spec.kind.value
        source = _source(m, spec)
        try:
            if spec.kind is SpecKind.INVARIANT:
                found = checker.invariant(spec.formula, spec.initially)
                if not complete and found.holds:
                    results.append(unknown(spec.name, kind, source))
                    continue
            elif not complete:
                results.append(unknown(spec.name, kind, source))
                continue
            elif spec.kind is SpecKind.LTL:
                found = checker.ltl(spec.formula)
            else:
                found = checker.ctl(spec.formula)
        except FormulaError as exc:
            results.append(PropertyResult(spec.name, kind, Verdict.UNSUPPORTED, method, None,
                                          time.monotonic() - t0, None, source, str(exc)))
            continue
        results.append(_result(ctx, spec, found, method, source, t0))
    return VerifyReport(m.name, engine, tuple(results))


def _result(ctx: _Ctx, spec: Spec, found: Finding, method: str, source: str, t0: float) -> PropertyResult:
    g = ctx.checker.graph
    base = PropertyResult(spec.name, spec.kind.value, Verdict.PROVED, method, None, 0.0, None, source,
                          states=g.size)
    if found.holds:
        return replace(base, time_s=time.monotonic() - t0)
    cex = counterexample(ctx, found.path)
    return replace(base, verdict=Verdict.VIOLATED, counterexample=cex, bound=len(cex.ticks) - 1,
                   time_s=time.monotonic() - t0)
