"""The symbolic engines' verdicts equal the explicit-state engine's, and every
counterexample they report replays in the interpreter and violates its property there.

- Random small missions (the shared strategy, with range overflows): every invariant,
  `range_ok` and `deadlock` gets a definite verdict equal to the explicit engine's, a
  counterexample as short as the explicit engine's shortest one; an LTL verdict, when
  definite, is the explicit engine's; 200 missions a run (about 50 s; `SYMBOLIC_EXAMPLES=<n>`
  changes the count).
- The examples: the same, and the paper's printed pipeline properties (1)-(3) violated.
- Hand-made missions: reachable deadlocks, no initial state, every kind of fault (the
  environment update's too), fairness, BehaVerify's binary tree; a bounded search that
  cannot decide says `unknown` with its bound, never `proved`.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import bt_dsl
from bt_dsl.model import SpecKind
from bt_dsl.verify.compiled import CompiledMission, Unsupported
from bt_dsl.verify.explicit import ExplicitChecker
from bt_dsl.verify.mission_ts import InterpreterTS
from bt_dsl.verify.replay import confirm
from bt_dsl.verify.result import PropertyResult, Verdict
from bt_dsl.verify.symbolic import (
    Encoding,
    check_deadlock,
    check_invariant,
    check_ltl,
    check_range,
    check_spec,
)

from strategies import missions

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from families import binary_tree_bt, checklist_bt  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RANDOM = int(os.environ.get("SYMBOLIC_EXAMPLES", "200"))
SLOW = bool(os.environ.get("SYMBOLIC_SLOW"))
LTL_TIMEOUT = 10.0


#: seconds of explicit exploration before a random example is rejected (see
#: test_bundled_missions.EXPLORE_S: a mission whose choices multiply is for the benchmarks)
EXPLORE_S = 20.0


def explicit(m, limit: float | None = None) -> ExplicitChecker:
    """The explicit engine's graph of `m`; with `limit` (random examples only), an
    exploration that takes longer rejects the example."""
    try:
        ts = CompiledMission(m)
    except Unsupported:
        ts = InterpreterTS(m)
    ex = ExplicitChecker(ts, [f.expr for f in m.environment.fairs],
                         deadline=None if limit is None else time.monotonic() + limit)
    if not ex.complete:
        reject()
    return ex


def show(r: PropertyResult) -> str:
    lines = [f"{r.name} ({r.kind}): {r.verdict.value} by {r.method}, bound {r.bound}: {r.reason}"]
    if r.counterexample is not None:
        lines.append(f"loop_start={r.counterexample.loop_start}")
        lines += [f"  in  {i}" for i in r.counterexample.inputs]
        lines += [f"  out {t['tick']}: env={t['env']} bb={t['blackboard']} "
                  f"status={ {k: v for k, v in t['status'].items() if v != 'invalid'} }"
                  for t in r.counterexample.ticks]
    return "\n".join(lines)


def assert_replays(m, r: PropertyResult, context: str = "") -> None:
    problem = confirm(m, r)
    assert problem is None, f"the counterexample does not replay: {problem}\n{show(r)}\n{context}"


def agree(m, ex: ExplicitChecker, r: PropertyResult, holds: bool, context: str,
          shortest: int | None = None, decided: bool = True) -> None:
    """`r` agrees with the explicit verdict `holds` (and is definite if `decided`)."""
    if decided:
        assert r.verdict in (Verdict.PROVED, Verdict.VIOLATED), f"undecided: {show(r)}\n{context}"
    if r.verdict is Verdict.PROVED:
        assert holds, f"symbolic proves what the explicit engine refutes: {show(r)}\n{context}"
    if r.verdict is Verdict.VIOLATED:
        assert not holds, f"symbolic refutes what the explicit engine proves: {show(r)}\n{context}"
        if r.counterexample is not None:
            assert_replays(m, r, context)
        if shortest is not None:
            assert r.bound == shortest, (f"counterexample of {r.bound} ticks, the shortest has "
                                         f"{shortest}\n{show(r)}\n{context}")


def check_everything(source: str, encoding: Encoding, ltl_decided: bool = False,
                     limit: float | None = None) -> None:
    m = bt_dsl.load(source)
    ex = explicit(m, limit)
    g = ex.graph
    for spec in m.specs:
        if spec.kind is SpecKind.INVARIANT:
            found = ex.invariant(spec.formula, spec.initially)
            r = check_invariant(m, spec, bound=40, timeout=60, encoding=encoding)
            shortest = None if found.holds else len(found.path.states) - 1
            agree(m, ex, r, found.holds, source, shortest)
        elif spec.kind is SpecKind.LTL:
            found = ex.ltl(spec.formula)
            r = check_ltl(m, spec, bound=40, timeout=LTL_TIMEOUT, encoding=encoding)
            agree(m, ex, r, found.holds, source, decided=ltl_decided)
            if r.verdict is Verdict.VIOLATED:
                assert r.counterexample is not None and r.counterexample.loop_start is not None, show(r)
        else:
            r = check_spec(m, spec)
            assert r.verdict is Verdict.UNSUPPORTED and "nusmv" in r.reason, show(r)
    r = check_range(m, bound=40, timeout=60, encoding=encoding)
    first = min((g.depth[e.source] for e in g.errors.values()), default=None)
    agree(m, ex, r, not g.errors, source, None if first is None else first + 1)
    r = check_deadlock(m, bound=40, timeout=60, encoding=encoding)
    if not g.initial:
        assert r.verdict is Verdict.VIOLATED and r.bound == 0, show(r)
    else:
        dl = ex.deadlock()
        agree(m, ex, r, dl.holds, source, None if dl.holds else len(dl.path.states) - 1)


@settings(max_examples=RANDOM, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(missions(max_nodes=6, max_vars=2, max_env_vars=1, max_specs=2, spec_kinds=("invariant", "ltl"),
                allow_overflow=True), st.sampled_from(list(Encoding)))
def test_symbolic_verdicts_equal_the_explicit_engines_on_random_missions(source, encoding):
    check_everything(source, encoding, limit=EXPLORE_S)


SMALL_EXAMPLES = ["checklist", "counter", "docking", "patrol"]


@pytest.mark.parametrize("name", SMALL_EXAMPLES)
def test_symbolic_verdicts_equal_the_explicit_engines_on_the_examples(name):
    check_everything((EXAMPLES / f"{name}.bt").read_text(encoding="utf-8"), Encoding.BV, ltl_decided=True)


def test_the_pipeline_missions_invariants_are_decided_as_the_explicit_engine_decides_them():
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    ex = explicit(m)
    for spec in m.specs:
        if spec.kind is SpecKind.INVARIANT:
            found = ex.invariant(spec.formula, spec.initially)
            r = check_invariant(m, spec, timeout=60)
            agree(m, ex, r, found.holds, spec.name, None if found.holds else len(found.path.states) - 1)
    agree(m, ex, check_range(m, timeout=60), not ex.graph.errors, "range_ok")


@pytest.mark.parametrize("name", ["paper_1_battery", "paper_2_rows", "paper_3_tracking"])
def test_the_papers_printed_pipeline_properties_are_violated_with_a_replaying_lasso(name):
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    r = check_ltl(m, name, timeout=60)
    assert r.verdict is Verdict.VIOLATED and r.method == "ltl-bmc", show(r)
    assert r.counterexample.loop_start is not None
    assert_replays(m, r)


@pytest.mark.skipif(not SLOW, reason="slow: set SYMBOLIC_SLOW=1")
def test_the_pipeline_missions_ltl_specs_agree_with_the_explicit_engine():
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    ex = explicit(m)
    for spec in m.specs:
        if spec.kind is SpecKind.LTL:
            agree(m, ex, check_ltl(m, spec, timeout=120), ex.ltl(spec.formula).holds, spec.name, decided=False)


def test_a_corrected_pipeline_property_a_safety_one_is_proved_on_the_bad_prefix_tableau():
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    r = check_ltl(m, "battery_failsafe", timeout=120)
    assert r.verdict is Verdict.PROVED and r.method in ("k-induction", "pdr"), show(r)
    assert "bad prefix" in r.reason, show(r)


DEADLOCK = """
mission runs_dry
environment {
  fuel: int 0..3 = 3
  update { if fuel > 0 { fuel := fuel - 1 } }
  assume some_fuel: fuel > 0
}
blackboard { moving: bool = false }
action Move reads fuel writes moving {
  moving := true
  return running
}
tree sequence(reactive) root { Move }
"""


@pytest.mark.parametrize("encoding", list(Encoding), ids=lambda e: e.value)
def test_a_reachable_deadlock_is_found_with_a_path_to_it(encoding):
    m = bt_dsl.load(DEADLOCK)
    r = check_deadlock(m, encoding=encoding)
    # fuel 3 -> 2 -> 1; then the update senses 0, which the assume excludes
    assert r.verdict is Verdict.VIOLATED and r.bound == 2, show(r)
    assert_replays(m, r)


def test_assumes_that_exclude_every_initial_state_are_a_deadlock_at_tick_0():
    m = bt_dsl.load(DEADLOCK.replace("fuel: int 0..3 = 3", "fuel: int 0..3 = 0"))
    r = check_deadlock(m)
    assert r.verdict is Verdict.VIOLATED and r.bound == 0 and "no initial state" in r.reason, show(r)


def test_deadlock_freedom_under_a_satisfiable_assume_is_proved():
    m = bt_dsl.load(DEADLOCK.replace("assume some_fuel: fuel > 0", "assume some_fuel: fuel >= 0"))
    r = check_deadlock(m)
    assert r.verdict is Verdict.PROVED, show(r)


@pytest.mark.parametrize("encoding", list(Encoding), ids=lambda e: e.value)
def test_every_kind_of_fault_is_reported_as_range_ok_with_a_replaying_counterexample(encoding):
    from test_symbolic_successors import FAULTS

    base = bt_dsl.load(FAULTS)
    ex = explicit(base)
    # one fault at a time: turn the others off by editing the mission
    variants = {
        "environment": FAULTS.replace("if go { x := x + 1 } else { d := d - 1 }", "")
                             .replace("q := 2 div d", "q := 0").replace("q := x..d", "q := 0"),
        "x": FAULTS.replace("bump { n := n + 1 }", "bump { n := 0 }").replace("else { d := d - 1 }", "")
                   .replace("q := 2 div d", "q := 0").replace("q := x..d", "q := 0"),
        "div": FAULTS.replace("bump { n := n + 1 }", "bump { n := 0 }").replace("x := x + 1", "x := 2")
                     .replace("q := x..d", "q := 0"),
        "empty": FAULTS.replace("bump { n := n + 1 }", "bump { n := 0 }").replace("x := x + 1", "x := 2")
                       .replace("d := d - 1", "d := 1").replace("q := 2 div d", "q := 0"),
    }
    for what, source in {"all": FAULTS, **variants}.items():
        m = bt_dsl.load(source)
        ex = explicit(m)
        g = ex.graph
        r = check_range(m, encoding=encoding)
        first = min(g.depth[e.source] for e in g.errors.values()) + 1
        agree(m, ex, r, False, f"{what}\n{source}", first)
    del base, ex


def test_an_ltl_property_that_needs_fairness_is_proved_with_it_and_violated_without():
    source = checklist_bt(3)
    m = bt_dsl.load(source)
    r = check_ltl(m, "finishes", timeout=60)
    assert r.verdict is Verdict.PROVED and r.method == "liveness-to-safety", show(r)
    unfair = bt_dsl.load(source.replace("  fair progress_often: progress\n", ""))
    r = check_ltl(unfair, "finishes", timeout=60)
    assert r.verdict is Verdict.VIOLATED and r.counterexample.loop_start is not None, show(r)
    assert_replays(unfair, r)


@pytest.mark.parametrize("encoding", list(Encoding), ids=lambda e: e.value)
def test_the_binary_tree_benchmarks_invariant_is_violated_after_2_to_the_L_ticks(encoding):
    m = bt_dsl.load(binary_tree_bt(2))
    r = check_invariant(m, "below_max", encoding=encoding)
    assert r.verdict is Verdict.VIOLATED and r.bound == 4, show(r)
    assert_replays(m, r)
    r = check_ltl(m, "stays_at_max", timeout=60, encoding=encoding)
    assert r.verdict is Verdict.PROVED, show(r)


def test_a_bounded_search_that_cannot_decide_is_unknown_with_its_bound():
    m = bt_dsl.load(binary_tree_bt(3))
    r = check_invariant(m, "below_max", bound=4, timeout=60)
    assert r.verdict is Verdict.UNKNOWN and r.bound == 4 and "bound limit" in r.reason, show(r)
    r = check_ltl(m, "stays_at_max", bound=2, timeout=60, prove=False)
    assert r.verdict is Verdict.UNKNOWN and r.bound == 2 and "bound limit" in r.reason, show(r)


def test_a_pdr_time_limit_is_kept_even_where_spacer_ignores_its_own():
    # `F G` on the reference mission: liveness-to-safety, which PDR does not finish in
    # minutes; Spacer alone has run minutes past its timeout on such problems (the
    # child process that runs it is killed at the limit)
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    r = check_ltl(m, "mission_ends_station_keeping", timeout=3.0)
    assert r.verdict is Verdict.UNKNOWN and "time limit" in r.reason, show(r)
