"""The bundled checker's front door: `verify(mission, engine=...)` for the engines that need
no external tool (`bt_dsl.api.verify` dispatches here).

- `explicit`: the explicit-state engine only (`bundled.verify_bundled`); past its state
  limit or time limit, what it has not decided is `unknown`.
- `bmc`: the symbolic engines only (`bt_dsl.verify.symbolic`: BMC and k-induction for
  invariants and `range_ok`, bounded LTL and liveness-to-safety for LTL; CTL unsupported).
- `bundled` (default): per property. The explicit-state engine runs first and decides
  everything when the reachable space fits under its state limit
  (`bundled.DEFAULT_MAX_STATES`, measured in benchmarks/RESULTS.md); a property it leaves
  undecided past the limit goes to the symbolic engines (their `method` says so), and CTL,
  which only an exhaustive engine decides, becomes `unsupported` ("use --engine nusmv").
- `bound`: with `explicit` or `bundled`, explore at most K ticks deep (a bounded search:
  a violation within K ticks is reported, anything else is `unknown` with bound K, never
  `proved`); with `bmc`, the largest depth and induction k tried.
"""

from __future__ import annotations

import time
from dataclasses import replace

from bt_dsl.model import Mission
from bt_dsl.verify.bundled import DEFAULT_MAX_STATES, verify_bundled
from bt_dsl.verify.result import PropertyResult, Verdict, VerifyReport

ENGINES = ("bundled", "explicit", "bmc")
#: seconds each symbolic fallback may take under `bundled` when no --timeout is given
FALLBACK_TIMEOUT = 60.0


def verify(mission: Mission, engine: str = "bundled", bound: int | None = None,
           only: list[str] | None = None, timeout: float | None = None,
           max_states: int | None = DEFAULT_MAX_STATES, progress=None) -> VerifyReport:
    if engine not in ENGINES:
        raise ValueError(f"engine '{engine}' is not one of the bundled checker's "
                         f"(available: {', '.join(ENGINES)})")
    if engine == "bmc":
        from bt_dsl.verify.symbolic import verify_symbolic

        return replace(verify_symbolic(mission, only=only, bound=bound, timeout=timeout, progress=progress),
                       engine=engine)
    start = time.monotonic()
    report = verify_bundled(mission, engine=engine, only=only, timeout=timeout,
                            max_states=max_states, max_depth=bound, progress=progress)
    if engine == "explicit" or bound is not None:
        return report
    results = list(report.results)
    todo = [k for k, r in enumerate(results) if r.verdict is Verdict.UNKNOWN]
    # safety first (BMC finds shallow counterexamples fast), each an equal share of the time
    todo.sort(key=lambda k: results[k].kind != "invariant")
    for n, k in enumerate(todo):
        share = None
        if timeout is not None:
            share = max(0.0, timeout - (time.monotonic() - start)) / (len(todo) - n)
        if progress is not None:
            progress(f"{results[k].name}: symbolic engines ({n + 1}/{len(todo)} undecided by the explicit engine)")
        results[k] = _symbolic_fallback(mission, results[k], share)
    return replace(report, results=tuple(results))


def _symbolic_fallback(m: Mission, r: PropertyResult, seconds: float | None) -> PropertyResult:
    """The property the explicit engine could not decide, handed to the symbolic engines."""
    if r.kind == "ctl":
        return replace(r, verdict=Verdict.UNSUPPORTED,
                       reason=f"{r.reason}; CTL needs the whole state space: use --engine nusmv")
    left = FALLBACK_TIMEOUT if seconds is None else seconds
    if left <= 0.0:
        return r
    from bt_dsl.verify import symbolic

    if r.name == "range_ok":
        got = symbolic.check_range(m, None, left)
    else:
        got = symbolic.check_spec(m, r.name, None, left)
    if got.verdict is Verdict.UNKNOWN:
        return replace(r, reason=f"explicit: {r.reason}; {got.method}: {got.reason}")
    return replace(got, states=r.states, reason=got.reason or f"explicit: {r.reason}")
