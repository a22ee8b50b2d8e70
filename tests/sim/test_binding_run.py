"""End to end: the generated py_trees code of `.bt` missions flying the simulated vehicle
through their bindings, with the runtime monitors watching.

A failing test prints the mission's phases (blackboard `status` and the action in command,
tick by tick where they change) and the metrics.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from sim_missions import write_survey
from sim_scenarios import SHORT

from bt_dsl import api
from bt_dsl.sim.monitor import FindingKind
from bt_dsl.sim.runner import RunLog
from bt_dsl.sim.world import generate_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "pipeline_inspection.bt"
BINDING = ROOT / "examples" / "pipeline_inspection.sim.toml"
#: the file's own (verification-sized) timers; the binding flies field values
FILE_VALUES = api.load(EXAMPLE).const_values


def phases(log: RunLog) -> str:
    out, prev = [], None
    for tk in log.ticks:
        mm = tk.get("mission", {})
        bb = mm.get("blackboard", {})
        key = (bb.get("status"), mm.get("owner"), tk["maneuver"])
        if key != prev:
            owner = (mm.get("owner") or "-").rsplit("/", 1)[-1]
            out.append(f"t={tk['t']:6.0f} status={bb.get('status')} owner={owner} manoeuvre={tk['maneuver']} "
                       f"depth={tk['true'][2]:.1f}")
            prev = key
    return "\n".join(out[:60])


def describe(run) -> str:  # noqa: ANN001
    m = run.metrics
    return (f"{phases(run.log)}\ndetected {m.detected_pct:.1f} % inspected {m.inspected_pct:.1f} % "
            f"safe {m.safe}\n{run.run_metrics}\nmonitor {run.monitor.to_json()['findings']} "
            f"{[(s.name, s.episodes[:1]) for s in run.monitor.specs if s.violated]}")


@pytest.fixture(scope="module")
def short():
    return generate_scenario(SHORT, 7, name="short")


def test_the_example_mission_detects_tracks_inspects_and_ends_at_the_surface(short) -> None:  # noqa: ANN001
    # with the file's timers (3-tick loss, 4-tick re-search) the vehicle loses the pipe
    # often, but every phase still runs
    run = api.simulate(EXAMPLE, short, BINDING, seed=7, baseline=False, constants=FILE_VALUES)
    msg = describe(run)
    active = run.run_metrics
    assert active["active_s.GoToDetection"] > 0 and active["active_s.TrackingTask"] > 0, msg
    assert active["active_s.InspectSegments"] > 0 and active["active_s.FinalStationKeeping"] >= 60, msg
    assert run.metrics.recorded_points > 20 and run.metrics.detected_pct > 5.0, msg
    assert any(tk["camera"] for tk in run.log.ticks), msg
    last = run.log.ticks[-1]
    assert last["maneuver"] == "station_keeping" and last["true"][2] < 0.2, msg
    assert run.monitor.violations == 0 and not run.monitor.findings and run.metrics.safe, msg
    # the paper's property (2) as printed is violated in the run, as in the model
    reports = {s.name: s for s in run.monitor.specs}
    assert reports["paper_2_rows"].violated and reports["paper_2_rows"].episodes[0].tick == 0, msg
    # a completion is its own action's: an action that starts a tick after the previous one
    # finished does not see that one's `nav_done` (within one tick, a memory sequence moving
    # from FinalSurface to FinalStationKeeping shares the tick's inputs: not checked)
    prev: set[str] = set()
    later = ("GoToDetection", "TrackingTask", "InspectSegments", "GoToLastKnown", "RowsTask")
    for tk in run.log.ticks:
        mm = tk["mission"]
        started = {p for p in set(mm["running"]) - prev if p.endswith(later)}
        assert not (started and mm["env"]["nav_done"]), f"t={tk['t']}: {started} started with nav_done\n{msg}"
        prev = set(mm["running"])
    # the log carries the mission's side of each tick and the monitor report
    assert run.log.header["monitor"]["violations"] == 0
    assert run.log.ticks[5]["mission"]["env"].keys() == {"detection", "battery_warning", "zone_warning", "nav_done"}


def test_with_the_bindings_field_timers_the_mission_covers_most_of_the_pipe(short) -> None:  # noqa: ANN001
    run = api.simulate(EXAMPLE, short, BINDING, seed=7, baseline=False)
    msg = describe(run)
    flown = {c.name: (c.value, c.file_value) for c in run.bound.mission.overridden_consts}
    assert flown == {"LOSS_TICKS": (20, 3), "SEARCH_TICKS": (90, 4), "MAX_REACQUISITIONS": (5, 2)}
    assert run.to_json()["constants"]["LOSS_TICKS"] == {"value": 20, "file": 3}
    # the generated code that flew says so in its header
    pkg = Path(run.bound.package.folder) / run.bound.package.name
    headers = [f.read_text(encoding="utf-8").split("\n", 4)[2] for f in sorted(pkg.glob("*.py"))]
    assert headers and all("LOSS_TICKS = 20 (file: 3)" in h for h in headers), headers
    assert run.metrics.detected_pct > 80.0 and run.metrics.inspected_pct > 70.0, msg
    assert run.metrics.false_segments <= 1 and run.monitor.violations == 0 and run.metrics.safe, msg


def test_low_battery_triggers_the_failsafe_surface_then_station_keeping() -> None:
    run = api.simulate(EXAMPLE, "low-battery", BINDING, seed=1, baseline=False)
    msg = describe(run)
    kinds = [tk["maneuver"] for tk in run.log.ticks]
    low = next(i for i, tk in enumerate(run.log.ticks) if tk["signals"]["battery_low"])
    assert "surface" in kinds[low:low + 3] and kinds[-1] == "station_keeping", msg
    assert run.run_metrics["active_s.EmergencySurface"] > 0 and run.run_metrics["active_s.station_keeping"] >= 60, msg
    assert run.log.ticks[-1]["true"][2] < 0.2 and not run.metrics.battery_low_unhandled, msg
    reports = {s.name: s for s in run.monitor.specs}
    # (1) as printed: the tick the warning arrives the vehicle is surfacing, not station keeping
    first = reports["paper_1_battery"].episodes[0]
    assert first.tick == low + 1 and first.vehicle is not None and first.vehicle.depth > 1.0, msg
    assert not reports["battery_failsafe"].violated and run.monitor.violations == 0, msg


def test_a_surface_that_trusts_a_stale_completion_is_caught_and_the_fix_holds() -> None:
    # low-battery seed 2: the battery warning arrives in the tick GoToDetection's Goto arrives
    flown = api.simulate(EXAMPLE, "low-battery", BINDING, seed=2, baseline=False)
    assert not flown.metrics.battery_low_unhandled and flown.metrics.safe, describe(flown)
    example = api.simulate(EXAMPLE, "low-battery", BINDING, seed=2, baseline=False, constants=FILE_VALUES)
    kept_deep = any(tk["maneuver"] == "station_keeping" and tk["true"][2] > 1.0 for tk in example.log.ticks)
    # the safety metric sees what the model cannot: station keeping without having surfaced
    assert kept_deep == example.metrics.battery_low_unhandled, describe(example)


def test_a_user_mission_bound_without_python_is_monitored(tmp_path) -> None:  # noqa: ANN001
    bt, binding, scenario = write_survey(tmp_path)
    run = api.simulate(bt, scenario, seed=3, baseline=False, duration=1500)
    msg = describe(run)
    order = [k for i, k in enumerate(tk["maneuver"] for tk in run.log.ticks)
             if i == 0 or run.log.ticks[i - 1]["maneuver"] != k]
    assert order == ["goto", "rows", "surface"], msg
    assert run.run_metrics["active_s.Lawnmower"] > 100 and run.run_metrics["active_s.Abort"] == 0, msg
    reports = {s.name: s for s in run.monitor.specs}
    ep = reports["shallow"].episodes[0]  # the planted violation: deeper than 8 m
    assert ep.vehicle is not None and 8.0 <= ep.vehicle.depth < 9.0 and ep.time == ep.tick - 1, msg
    assert not reports["phases_in_order"].violated, msg
    # the vehicle starts at the surface: the world breaks `assume submerged` until it dives
    (finding,) = run.monitor.findings
    assert finding.kind is FindingKind.ASSUMPTION and finding.episode.tick == 0, msg
    assert "submerged" in finding.episode.detail and finding.episode.ticks > 1, msg
    assert not run.ok


def test_a_campaign_adds_the_monitor_verdicts_to_every_runs_metrics(tmp_path) -> None:  # noqa: ANN001
    bt, binding, scenario = write_survey(tmp_path)
    with ThreadPoolExecutor(2) as ex:
        report = api.simulate_campaign(bt, scenario, seeds=[1, 2], executor=ex, baseline=False, duration=200)
    assert report.result.failures == 0, report.result.runs[0].error
    assert [r.seed for r in report.result.runs] == [1, 2]
    assert all(r.metrics["assumption_violations"] > 0 for r in report.result.runs)
    assert report.runs_with_assumption_violations == 2 and not report.ok
    assert report.result.summary["ticks"].median == 201
