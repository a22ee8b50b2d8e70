"""The bundled checker on missions: every counterexample replays in the interpreter and
violates its property there; the compiled and the interpreter-driven explorations agree;
the binary-tree benchmark gets its known verdicts; limits give `unknown`, never `proved`."""

from __future__ import annotations

import time

import pytest
from hypothesis import HealthCheck, given, reject, settings

import bt_dsl
from bt_dsl.verify.bundled import verify_bundled
from bt_dsl.verify.explicit import ExplicitChecker
from bt_dsl.verify.mission_ts import InterpreterTS
from bt_dsl.verify.result import Verdict

from strategies import missions
from verify_support import assert_confirmed, binary_tree_bt, describe

SETTINGS = settings(max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
#: a random mission whose choices multiply (a dozen open choices in one tick is half a
#: million pick paths per state) is left to the benchmarks: past this many seconds of
#: exploration the example is rejected, never judged
EXPLORE_S = 20.0


def explored_in_time(report) -> bool:
    return not any(r.verdict is Verdict.UNKNOWN and "time limit" in r.reason for r in report.results)


@SETTINGS
@given(missions(max_nodes=8, allow_overflow=True))
def test_every_counterexample_replays_and_violates_its_property(source):
    m = bt_dsl.load(source)
    report = verify_bundled(m, timeout=EXPLORE_S)
    if not explored_in_time(report):
        reject()
    names = [r.name for r in report.results]
    assert "range_ok" in names and all(s.name in names for s in m.specs), describe(report)
    for r in report.results:
        assert r.verdict in (Verdict.PROVED, Verdict.VIOLATED), f"{r.name}: {r.reason}\n{source}"
        if r.verdict is Verdict.VIOLATED and r.kind != "vacuity" and r.reason != "no initial state satisfies the assumes":
            assert_confirmed(m, r, source)


@SETTINGS
@given(missions(max_nodes=6, max_vars=2, max_env_vars=1))
def test_compiled_and_interpreted_exploration_agree(source):
    m = bt_dsl.load(source)
    fair = [f.expr for f in m.environment.fairs]
    fast = verify_bundled(m, timeout=EXPLORE_S)
    if not explored_in_time(fast):
        reject()
    slow = ExplicitChecker(InterpreterTS(m), fair, deadline=time.monotonic() + 4 * EXPLORE_S)
    if not slow.complete:
        reject()
    assert {r.name: r.states for r in fast.results if r.states is not None} == {
        r.name: slow.graph.size for r in fast.results if r.states is not None}
    for spec in m.specs:
        if spec.kind.value == "invariant":
            expected = slow.invariant(spec.formula, spec.initially).holds
        elif spec.kind.value == "ltl":
            expected = slow.ltl(spec.formula).holds
        else:
            expected = slow.ctl(spec.formula).holds
        got = next(r for r in fast.results if r.name == spec.name)
        assert (got.verdict is Verdict.PROVED) == expected, f"{spec.name}: {got}\n{source}"


@pytest.mark.parametrize("level", [1, 2, 3, 4, 5])
def test_binary_tree_benchmark_verdicts(level):
    m = bt_dsl.load(binary_tree_bt(level))
    report = {r.name: r for r in verify_bundled(m).results}
    assert report["stays_at_max"].verdict is Verdict.PROVED
    assert report["stays_at_max_ctl"].verdict is Verdict.PROVED
    inv = report["below_max"]
    assert inv.verdict is Verdict.VIOLATED
    # vv climbs by one per tick at best: the shortest counterexample takes 2^L ticks
    assert len(inv.counterexample.ticks) - 1 == 2 ** level
    assert report["range_ok"].verdict is Verdict.PROVED
    assert inv.states == 3 * 2 ** level + 1
    assert_confirmed(m, inv, f"binary tree L={level}")


COUNTER = """
mission counter
blackboard { n: int 0..20 = 0 }
action Inc writes n { if n < 20 { n := n + 1 } return success }
tree sequence(memory) main { Inc }
invariant tiny: n < 3
invariant small: n < 15
invariant bounded: n <= 20
ltl grows: F n == 20
"""


def test_a_state_limit_gives_unknown_but_keeps_shallow_counterexamples():
    m = bt_dsl.load(COUNTER)
    report = {r.name: r for r in verify_bundled(m, max_states=10).results}
    assert report["tiny"].verdict is Verdict.VIOLATED and len(report["tiny"].counterexample.ticks) == 4
    assert report["small"].verdict is Verdict.UNKNOWN
    assert report["bounded"].verdict is Verdict.UNKNOWN and "states" in report["bounded"].reason
    assert report["grows"].verdict is Verdict.UNKNOWN
    assert report["range_ok"].verdict is Verdict.UNKNOWN
    full = {r.name: r for r in verify_bundled(m).results}
    assert full["small"].verdict is Verdict.VIOLATED and len(full["small"].counterexample.ticks) == 16
    assert full["bounded"].verdict is Verdict.PROVED and full["grows"].verdict is Verdict.PROVED
    assert_confirmed(m, full["small"], COUNTER)


OVERFLOW = """
mission overflow
blackboard { n: int 0..3 = 0 }
action Inc writes n { n := n + 1 return success }
tree sequence(memory) main { Inc }
invariant fine: n <= 3
"""


def test_a_range_overflow_is_reported_with_the_failing_tick_as_last_input():
    m = bt_dsl.load(OVERFLOW)
    r = {r.name: r for r in verify_bundled(m).results}["range_ok"]
    assert r.verdict is Verdict.VIOLATED
    assert len(r.counterexample.ticks) == 4 and r.counterexample.inputs[-1]["tick"] == 4
    assert "'n'" in r.reason and "4" in r.reason
    assert_confirmed(m, r, OVERFLOW)


DEADLOCK = """
mission stuck
environment {
  x: int 0..3 = 0
  update { x := if x < 3 then x + 1 else 3 }
  assume not_three: x != 3
}
blackboard { b: bool = false }
check Low = x < 2
tree sequence(memory) main { Low }
ltl never_three: G x != 3
"""


def test_a_deadlock_is_its_own_result_with_a_path_to_it():
    m = bt_dsl.load(DEADLOCK)
    r = {r.name: r for r in verify_bundled(m).results}
    dl = r["deadlock"]
    assert dl.verdict is Verdict.VIOLATED and dl.kind == "deadlock"
    assert [t["env"]["x"] for t in dl.counterexample.ticks] == [0, 1, 2]
    assert_confirmed(m, dl, DEADLOCK)
    # LTL ranges over infinite runs only; there is none here, so it holds (vacuously)
    assert r["never_three"].verdict is Verdict.PROVED


def test_an_assume_that_excludes_every_initial_state_is_reported():
    src = DEADLOCK.replace("x: int 0..3 = 0", "x: int 0..3 = 3")
    r = {r.name: r for r in verify_bundled(bt_dsl.load(src)).results}
    assert r["deadlock"].verdict is Verdict.VIOLATED and "no initial state" in r["deadlock"].reason


def test_past_the_state_limit_bundled_hands_invariants_to_the_symbolic_engines():
    from bt_dsl.verify.engine import verify

    m = bt_dsl.load(COUNTER)
    report = {r.name: r for r in verify(m, max_states=10, only=["small", "range_ok"], timeout=60).results}
    small = report["small"]
    assert small.verdict is Verdict.VIOLATED and small.method != "explicit", small
    assert len(small.counterexample.ticks) == 16
    assert_confirmed(m, small, COUNTER)
    assert report["range_ok"].verdict is not Verdict.UNKNOWN or "explicit" in report["range_ok"].reason
