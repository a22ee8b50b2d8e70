"""NuSMV on the emitted SMV agrees with brute-force exploration of the interpreter.

For every example, a set of hand-made missions (one per corner of the semantics) and random
missions of the shared strategy (`tests/strategies.py`): every verdict of NuSMV 2.5.4 (BDD
mode) equals the verdict on the interpreter's reachable state graph (`successors`, explored
breadth first; LTL/CTL through the bundled checker's explicit engine on that graph),
`range_ok` holds exactly when no tick can fault, a deadlock is reported exactly when a
state has no successor, NuSMV's reachable-state count equals the number of distinct
interpreter states (as the SMV observes them), and every counterexample replays from its
input trace (`bt_dsl.interp.replay`) and violates its property there.

Skipped, with the reason, where NuSMV is not installed (scripts/install-nusmv.sh).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from strategies import missions, small_missions

import bt_dsl
import bt_dsl.api
from bt_dsl import interp
from bt_dsl.backends import EmitOptions
from bt_dsl.backends.smv import translate
from bt_dsl.model import SpecKind, Status
from bt_dsl.model.evaluate import evaluate
from bt_dsl.verify.explicit import ExplicitChecker
from bt_dsl.verify.external import UNCONFIRMED, EngineNotFound, find_engine, verify_external
from bt_dsl.verify.lasso import violates
from bt_dsl.verify.mission_ts import InterpreterTS
from bt_dsl.verify.result import Verdict

try:
    find_engine("nusmv")
    HAVE_NUSMV = True
except EngineNotFound:
    HAVE_NUSMV = False

pytestmark = pytest.mark.skipif(not HAVE_NUSMV, reason="NuSMV is not installed "
                                "(scripts/install-nusmv.sh builds it into ~/.local/bin)")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.bt"))

# ---- hand-made missions: each one exercises a corner of the tick semantics ---------------

MISSIONS = {
    # memory sequence pre-empted by a reactive guard: halts, on_halt, persistent locals
    "halts": """
mission halts
enum Mode { idle, busy, done }
environment {
  alarm: bool
  level: int 0..2
}
blackboard {
  halts: int 0..3 = 0
  work: int 0..3 = 0
  mode: Mode = idle
}
action Work writes work, halts, mode {
  var steps: int 0..2 = 0
  mode := busy
  if steps < 2 {
    steps := steps + 1
    return running
  }
  steps := 0
  work := min(work + 1, 3)
  return success | failure
  on_halt {
    halts := min(halts + 1, 3)
    mode := idle
  }
}
action Idle writes mode {
  mode := {idle, done}
  return running | success
}
check Alarm = alarm
check High = level >= 2
tree selector(reactive) root {
  sequence(reactive) guard { Alarm  Idle }
  sequence(memory) job {
    Work as W1
    inverter { High }
    Work as W2
  }
  selector(memory) fallback_job {
    inverter { High }
    Idle as I2
  }
}
invariant halts_small: halts <= 2
invariant busy_when_working: W1.running -> mode == busy
ltl eventually_alarm_idle: G (alarm -> F guard.active)
ltl work_done: G F W2.success
ctl reach_done: EF (work == 3)
ctl always_alarm: AG (alarm -> guard.active)
invariant initially start: mode == idle
""",
    # every parallel policy, synchronise, and the counting decorators under a parallel
    "parallels": """
mission par
environment { go: bool }
blackboard { a: int 0..2 = 0  b: bool = false }
action Step reads go writes a {
  if go { a := min(a + 1, 2) return success }
  return running | failure
}
action Flip writes b {
  b := any
  if b { return success }
  return running
}
tree sequence(reactive) root {
  parallel(success_on_one) p1 { Step as S1  Flip as F1 }
  parallel(success_on_all, synchronise) p2 { Step as S2  Flip as F2  repeat(2) { Flip as F3 } }
  parallel(success_on_selected: F4, synchronise) p3 { retry(2) { Step as S3 } Flip as F4 }
  parallel(success_on_all) p4 { one_shot(on_success) { Flip as F5 }  one_shot(on_completion) { Step as S4 } }
}
invariant a_ok: a <= 2
ltl p2_progress: G F p2.success
ltl next_tick: G (p2.running -> X root.active)
ctl can_succeed: EF root.success
invariant f3_sync: F3.success -> p2.active
""",
    # every status remap, timeout and repeat; choices with non-constant options
    "decorators": """
mission deco
environment { e: int 0..1 }
blackboard { n: int 0..2 = 1 }
action Choose reads e writes n {
  var k: int 0..2 = 0
  k := 0..n
  n := {e, k, 1}
  if n == 0 { return failure }
  return running | success
}
action Toss { return running | success | failure }
tree sequence(memory) root {
  timeout(2) { Choose as C1 }
  success_is_failure { Toss as C2 }
  failure_is_success { Toss as C3 }
  running_is_failure { Toss as C4 }
  running_is_success { Toss as C5 }
  success_is_running { Toss as C6 }
  timeout(3) { repeat(2) { Choose as C7 } }
}
invariant n_ok: n <= 2
ltl c7_eventually: F C7.active
ctl c1_again: AG EF C1.active
""",
    # faults: overflow, division by zero, an empty range, a fault in the environment update
    "faults": """
mission faults
environment {
  z: int 0..2
  t: int 0..3 = 0
  update {
    if z == 2 { t := t + 1 }
  }
}
blackboard { x: int 0..2 = 0  y: int -3..3 = 0 }
action Inc reads z writes x, y {
  x := x + 1
  y := 6 div z
  return success | failure
}
action Low reads x writes y {
  y := x..(x - 1)
  return success
}
tree selector(reactive) root { Inc  Low }
invariant x_small: x < 2
ltl f: F x == 2
""",
    # an assume that blocks every successor: a deadlock
    "deadlock": """
mission dl
environment {
  e: int 0..3 = 0
  f: bool
  update {
    if e < 3 { e := e + 1 }
  }
  assume lim: e < 3
  fair ff: f
}
blackboard { c: int 0..1 = 0 }
action Act reads f writes c { if f { c := 1 - c } return success }
tree sequence(reactive) root { Act }
invariant c_ok: c <= 1
ltl l: G F (c == 1)
""",
    # names that are SMV keywords or constants
    "names": (Path(__file__).resolve().parents[1] / "fixtures" / "smv_reserved_names.bt").read_text(encoding="utf-8"),
    # an environment update with guarded choices, assumes and fairness; LTL with U, R, W
    "environment": """
mission env
enum Light { red, amber, green }
environment {
  light: Light = red
  car: bool
  update {
    if light == red { light := {red, green} }
    elif light == green { light := {green, amber} }
    else { light := red }
  }
  assume no_car_on_red: not (car and light == red)
  fair changes: light == red
}
blackboard { passed: int 0..2 = 0  waiting: bool = false }
action Pass reads car writes passed, waiting {
  if car { passed := min(passed + 1, 2)  waiting := false  return success }
  waiting := true
  return running
}
check Go = light == green
tree sequence(reactive) crossing { Go  Pass }
ltl red_again: G F light == red
ltl wait_until: G (waiting -> (waiting U (not waiting) or G waiting))
ltl released: (light == green) R (not Pass.success)
ltl weak: (not Pass.active) W Go.success
invariant initially no_pass_on_red: light == red -> not Pass.active
ctl can_pass: AG EF Pass.success
""",
}


# ---- the oracle: the interpreter's reachable graph ---------------------------------------

@dataclass
class Oracle:
    holds: dict[str, bool]  # spec name (and range_ok, deadlock) -> holds
    states: int  # distinct states as the SMV observes them


def oracle(m, model) -> Oracle:
    """Verdicts on the interpreter's reachable graph, and its size as `model` (the SMV)
    sees states: observed statuses of the nodes specs read, py_trees statuses as far as the
    SMV keeps them, no halted set."""
    ec = ExplicitChecker(InterpreterTS(m), fairness=[f.expr for f in m.environment.fairs])
    g = ec.graph
    assert g.complete
    lay = interp.layout(m)
    keep = [lay.index[p] for p, _ in model.status_vars]
    modes = [(lay.index[p], mode) for p, mode in model.py_trees_memory]
    parent = {c: n.index for n in lay.nodes for c in n.children}

    def kept(s, i, mode):
        if mode == "full":
            return s.status[i]
        if mode == "parallel":  # the status while the synchronised parent runs
            return s.status[i] if s.status[parent[i]] is Status.RUNNING else Status.INVALID
        return s.status[i] is Status.RUNNING

    def seen_as(s):
        st = tuple(kept(s, i, mode) for i, mode in modes if mode != "none")
        return (s.env, s.blackboard, s.locals, st, s.memory, tuple(s.observed[i] for i in keep))

    stepped = {t for targets in g.succ for t in targets}  # reached by one step or more
    holds: dict[str, bool] = {}
    for spec in m.specs:
        if spec.kind is SpecKind.INVARIANT:
            where = set(stepped) | (set(g.initial) if spec.initially else set())
            holds[spec.name] = all(evaluate(spec.formula, interp.StateFrame(m, g.states[i])) for i in where)
        elif spec.kind is SpecKind.LTL:
            holds[spec.name] = ec.ltl(spec.formula).holds
        else:
            holds[spec.name] = ec.ctl(spec.formula).holds
    holds["range_ok"] = not g.errors
    holds["deadlock"] = all(g.succ[i] or i in g.error_sources for i in range(g.size))
    count = len({seen_as(g.states[i]) for i in g.initial}) + len({seen_as(g.states[i]) for i in stepped})
    return Oracle(holds, count)


def _table(report, expect: Oracle) -> str:
    rows = [f"  {r.name:<28} {r.kind:<9} nusmv={r.verdict.value:<9} interpreter="
            f"{'holds' if expect.holds.get(r.name, True) else 'violated'} {r.reason}"
            for r in report.results]
    return "\n".join(rows)


def check_agreement(m, text: str = "", count: bool = True, options: EmitOptions | None = None) -> None:
    """NuSMV's verdicts equal the interpreter's; every counterexample replays and violates."""
    model = translate(m, options)
    report = verify_external(m, options=options)
    expect = oracle(m, model)
    where = f"mission:\n{text}\n" if text else f"mission {m.source}\n"
    problems = []
    names = {r.name for r in report.results}
    if not expect.holds["deadlock"] and "deadlock" not in names:
        problems.append("the interpreter has a deadlock that NuSMV did not report")
    deadlocked = not expect.holds["deadlock"]
    for r in report.results:
        want = expect.holds[r.name]
        if r.reason.startswith(UNCONFIRMED):
            problems.append(f"{r.name}: {r.reason}")
        if r.verdict is Verdict.UNKNOWN and deadlocked and r.kind in ("ltl", "ctl"):
            continue  # NuSMV's LTL/CTL answers do not cover runs that end in a deadlock
        if r.verdict not in (Verdict.PROVED, Verdict.VIOLATED):
            problems.append(f"{r.name}: no definite verdict ({r.verdict.value}: {r.reason})")
        elif (r.verdict is Verdict.PROVED) != want:
            problems.append(f"{r.name}: NuSMV says {r.verdict.value}, the interpreter's graph "
                            f"says {'holds' if want else 'violated'}")
        if r.verdict is Verdict.VIOLATED and r.counterexample is not None:
            bad = replay_violates(m, r)
            if bad:
                problems.append(f"{r.name}: {bad}")
    if count and not model.has_faults and report.results:
        got = report.results[0].states
        if got != expect.states:
            problems.append(f"NuSMV counts {got} reachable states, the interpreter {expect.states}")
    assert not problems, where + "\n".join(problems) + "\nverdicts:\n" + _table(report, expect)


def replay_violates(m, r) -> str:
    """'' if the counterexample's input trace replays in the interpreter and violates `r`'s
    property there; else what went wrong."""
    cex = r.counterexample
    lines = [json.dumps(x) for x in cex.inputs]
    n = len(cex.ticks) - 1
    if r.name == "range_ok":
        try:
            interp.replay(m, lines, ticks=n + 1)
        except interp.InterpError:
            return ""
        return "the input trace replays without a fault"
    try:
        trace = interp.replay(m, lines, ticks=n)
    except Exception as exc:  # noqa: BLE001 - any failure to replay is the finding
        return f"the input trace does not replay: {exc}"
    if trace.observations() != list(cex.ticks):
        return "the replayed output trace differs from the counterexample's"
    frames = [interp.StateFrame(m, s) for s in trace.states]
    if r.kind == "deadlock":
        return "" if not interp.successors(m, trace.states[-1]) else "the last state has successors"
    spec = next(s for s in m.specs if s.name == r.name)
    if spec.kind is SpecKind.INVARIANT:
        return "" if not evaluate(spec.formula, frames[-1]) else "the invariant holds in the last state"
    if spec.kind is SpecKind.LTL:
        return "" if violates(spec.formula, frames, cex.loop_start) else "the run satisfies the formula"
    return ""


# ---- the tests ---------------------------------------------------------------------------

@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_agree_with_the_interpreter(path):
    check_agreement(bt_dsl.load(str(path)))


@pytest.mark.parametrize("name", sorted(MISSIONS))
def test_hand_made_missions_agree_with_the_interpreter(name):
    check_agreement(bt_dsl.load(MISSIONS[name]), MISSIONS[name])


@pytest.mark.parametrize("name", ["environment", "parallels"])
def test_the_exact_encoding_has_the_interpreters_states(name):
    """With every py_trees status and every node's status as state, NuSMV's reachable
    states are exactly the interpreter's (less the halted sets)."""
    m = bt_dsl.load(MISSIONS[name])
    opts = EmitOptions(extra={"observe": "all", "py_trees_status": "full"})
    model = translate(m, opts)
    assert all(mode == "full" for _, mode in model.py_trees_memory)
    report = verify_external(m, options=opts)
    assert not any(r.reason.startswith(UNCONFIRMED) for r in report.results), report
    assert report.results[0].states == oracle(m, model).states


def test_faults_are_reported_as_range_ok_with_a_replayable_trace():
    m = bt_dsl.load(MISSIONS["faults"])
    r = {x.name: x for x in verify_external(m).results}["range_ok"]
    assert r.verdict is Verdict.VIOLATED and r.counterexample is not None
    last = r.counterexample.inputs[-1]
    with pytest.raises(interp.InterpError):
        interp.replay(m, [json.dumps(x) for x in r.counterexample.inputs], ticks=last["tick"])


def test_a_deadlock_is_reported_with_a_path_to_it():
    m = bt_dsl.load(MISSIONS["deadlock"])
    results = {x.name: x for x in verify_external(m).results}
    dl = results["deadlock"]
    assert dl.verdict is Verdict.VIOLATED and dl.counterexample is not None, dl.reason
    trace = interp.replay(m, [json.dumps(x) for x in dl.counterexample.inputs])
    assert interp.successors(m, trace.states[-1]) == []
    assert results["l"].verdict is Verdict.UNKNOWN and "deadlock" in results["l"].reason


def test_bmc_finds_counterexamples_and_never_proves_ltl():
    m = bt_dsl.load(ROOT / "examples" / "counter.bt")
    results = {x.name: x for x in verify_external(m, bound=8).results}
    assert results["below_top"].verdict is Verdict.VIOLATED
    assert results["below_top"].method == "nusmv-bmc"
    assert replay_violates(m, results["below_top"]) == ""
    assert results["top_is_final"].verdict is Verdict.UNKNOWN
    assert results["top_is_final"].bound == 8
    assert results["top_is_final_ctl"].verdict is Verdict.UNSUPPORTED


def test_bmc_on_a_short_bound_says_unknown_not_proved():
    m = bt_dsl.load(ROOT / "examples" / "counter.bt")
    r = {x.name: x for x in verify_external(m, bound=2).results}["below_top"]
    assert r.verdict is Verdict.UNKNOWN and r.bound == 2, r


def test_only_restricts_the_checked_specs():
    m = bt_dsl.load(ROOT / "examples" / "counter.bt")
    report = verify_external(m, only=["below_top"])
    assert [r.name for r in report.results] == ["below_top"]
    with pytest.raises(KeyError):
        verify_external(m, only=["no_such_spec"])


def _load_drawn(source: str):
    """The drawn mission; a draw the front end rejects is the strategy's business (its own
    tests check that every draw loads), not this comparison's."""
    mission, diags, _ = bt_dsl.api.analyse_source(source)
    assume(mission is not None)
    return mission


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=small_missions())
def test_random_small_missions_agree_with_the_interpreter(source):
    check_agreement(_load_drawn(source), source)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=missions(max_nodes=6, allow_overflow=True))
def test_random_missions_with_overflow_agree_with_the_interpreter(source):
    check_agreement(_load_drawn(source), source)


EXACT = EmitOptions(extra={"observe": "all", "py_trees_status": "full"})


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=missions(max_nodes=6))
def test_random_missions_in_the_exact_encoding_have_the_interpreters_states(source):
    """Every py_trees status kept and every node observed: NuSMV's reachable states are the
    interpreter's, one for one (less the halted sets), and the verdicts agree."""
    check_agreement(_load_drawn(source), source, options=EXACT)
