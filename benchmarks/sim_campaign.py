"""Acceptance measurements of the bound pipeline mission in the simulator (issue 7).

Runs the GENERATED py_trees code of the pipeline mission through its binding
(`examples/pipeline_inspection.sim.toml`), with the runtime monitors on:

1. speed: one nominal mission (about 1.2 h simulated), best of ``--repeat``, real-time factor
   including the generated tree ticking at 1 Hz and the monitors; next to it, the plain-Python
   reference controller of tests/sim in the same session (the simulator alone);
2. campaigns of ``--seeds`` seeds per preset (``--presets``) of the ONE mission file with the
   timers its binding flies (``[constants]``: LOSS_TICKS 20, SEARCH_TICKS 90,
   MAX_REACQUISITIONS 5) and, on nominal and low-battery, with the file's own
   verification-sized values (3, 4, 2): detected / camera-inspected length (median,
   5-95 %), safety events, monitor violations, assumption breaks, and for ``low-battery``
   whether the failsafe was seen in every run;
3. a ``--big``-run campaign (default 100) of the flown mission on ``--jobs`` processes
   (default 2), with its wall time;
4. the flown values verified: the bundled checker on the mission with the binding's
   constants (states, time, verdicts against the file's values).

    python benchmarks/sim_campaign.py [--seeds 20] [--big 100] [--jobs 2] [--append]

``--append`` adds the tables to benchmarks/RESULTS.md.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "sim"))

from sim_reference_controller import ReferenceController  # noqa: E402

import bt_dsl  # noqa: E402
from bt_dsl import api  # noqa: E402
from bt_dsl.sim.binding import binding_constants  # noqa: E402
from bt_dsl.sim.mission import simulate_mission  # noqa: E402
from bt_dsl.sim.runner import Simulation  # noqa: E402
from bt_dsl.sim.world import generate_scenario  # noqa: E402

EXAMPLE = ROOT / "examples" / "pipeline_inspection.bt"
BINDING = ROOT / "examples" / "pipeline_inspection.sim.toml"
#: constants of each configuration flown (None: the binding's [constants])
CONFIGS = {"flown (binding)": None, "file values": bt_dsl.load(EXAMPLE).const_values}
#: presets each configuration flies (the file's values only where they are compared)
FILE_VALUE_PRESETS = ("nominal", "low-battery")


def speed(repeat: int, seed: int) -> list[str]:
    scenario = generate_scenario("nominal", seed)
    bound = api.bind(EXAMPLE, BINDING)
    best = None
    ref = None
    # interleaved, best of each: the machine is shared, its load moves between runs
    for _ in range(repeat):
        run = simulate_mission(bound, scenario, seed, baseline=False)
        sim_t = run.log.ticks[-1]["t"]
        if best is None or run.wall_s < best.wall_s:
            best = run
        sim = Simulation(scenario)
        ctrl = ReferenceController(sim.info)
        t0 = time.perf_counter()
        log = sim.run(ctrl)
        wall = time.perf_counter() - t0
        if ref is None or wall < ref[0]:
            ref = (wall, log.ticks[-1]["t"])
    assert best and ref
    wall, sim_t, ticks = best.wall_s, best.log.ticks[-1]["t"], best.run_metrics["ticks"]
    us = 1e6 / ticks
    lines = [
        "| controller | simulated | wall (best of %d) | real-time factor |" % repeat,
        "|---|---|---|---|",
        f"| generated py_trees mission (binding's timers) + binding + monitors, {ticks} ticks at 1 Hz "
        f"| {sim_t:.0f} s | {wall:.2f} s | **{sim_t / wall:,.0f}x** |",
        f"| plain-Python reference controller (tests/sim) | {ref[1]:.0f} s | {ref[0]:.2f} s "
        f"| {ref[1] / ref[0]:,.0f}x |",
        "",
        f"Of the bound run's wall time: the generated code (sense + tick) {best.tree_s:.2f} s "
        f"({best.tree_s * us:.0f} us/tick), binding and monitors {best.controller_s - best.tree_s:.2f} s "
        f"({(best.controller_s - best.tree_s) * us:.0f} us/tick), the simulator {wall - best.controller_s:.2f} s.",
    ]
    print("\n".join(lines), flush=True)
    return lines


def _fmt(s) -> str:  # noqa: ANN001
    return "-" if s is None else f"{s.median:.1f} [{s.p5:.1f}, {s.p95:.1f}]"


def campaigns(presets: list[str], seeds: int, jobs: int) -> list[str]:
    lines = [
        "| mission | preset | runs | detected % | inspected % | duration s | unsafe runs | monitor violations "
        "| assumption breaks | failsafe seen | wall |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for preset in presets:
        for name, consts in CONFIGS.items():
            if consts is not None and preset not in FILE_VALUE_PRESETS:
                continue
            rep = api.simulate_campaign(EXAMPLE, preset, BINDING, seeds=range(seeds), jobs=jobs, baseline=False,
                                        constants=consts)
            r = rep.result
            s = r.summary
            fs = "-"
            if preset == "low-battery":
                seen = sum(1 for x in r.runs if x.metrics and x.metrics["active_s.EmergencySurface"] > 0
                           and x.metrics["active_s.station_keeping"] >= 60 and not x.metrics["battery_low_unhandled"])
                fs = f"{seen}/{len(r.runs)}"
            viol = sum(x.metrics["monitor_violations"] for x in r.runs if x.metrics)
            assum = sum(x.metrics["assumption_violations"] for x in r.runs if x.metrics)
            row = (f"| {name} | {preset} | {len(r.runs)} ({r.failures} crashed) | {_fmt(s.get('detected_pct'))} "
                   f"| {_fmt(s.get('inspected_pct'))} | {_fmt(s.get('duration_s'))} | {r.unsafe} | {viol} "
                   f"| {assum} | {fs} | {rep.wall_s:.0f} s |")
            lines.append(row)
            print(row, flush=True)
    return lines


def big(runs: int, jobs: int) -> list[str]:
    rep = api.simulate_campaign(EXAMPLE, "nominal", BINDING, seeds=range(1000, 1000 + runs), jobs=jobs,
                                baseline=True)
    r = rep.result
    s = r.summary
    per_run = [x.wall_s for x in r.runs]
    lines = [
        f"{runs} runs of the flown mission on `nominal` (seeds 1000..{999 + runs}, lawnmower baseline "
        f"included) on {jobs} processes: **{rep.wall_s:.0f} s wall** "
        f"({sum(per_run) / len(per_run):.1f} s per run in a worker); {r.failures} crashed, {r.unsafe} unsafe, "
        f"{rep.runs_with_violations} with monitor violations, {rep.runs_with_assumption_violations} with "
        f"assumption breaks; detected {_fmt(s.get('detected_pct'))} %, inspected "
        f"{_fmt(s.get('inspected_pct'))} %, efficiency (time) {_fmt(s.get('efficiency_time'))}.",
    ]
    print("\n".join(lines), flush=True)
    return lines


def verified() -> list[str]:
    """The bundled checker on the mission with the binding's constants, next to the file's
    values: what flies is what is proved."""
    flown = binding_constants(BINDING)
    rows = []
    verdicts = {}
    for name, consts in (("file values", None), ("flown (binding)", flown)):
        t0 = time.perf_counter()
        rep = api.verify(bt_dsl.load(EXAMPLE, constants=consts))
        wall = time.perf_counter() - t0
        verdicts[name] = {r.name: r.verdict.value for r in rep.results}
        states = next((r.states for r in rep.results if r.states is not None), None)
        rows.append(f"| {name} | {', '.join(f'{k}={v}' for k, v in (consts or {}).items()) or '3, 4, 2'} "
                    f"| {states:,} | {wall:.1f} s | "
                    f"{sum(v == 'proved' for v in verdicts[name].values())} proved, "
                    f"{sum(v == 'violated' for v in verdicts[name].values())} violated |")
        print(rows[-1], flush=True)
    same = verdicts["file values"] == verdicts["flown (binding)"]
    flags = " ".join(f"-D {k}={v}" for k, v in flown.items())
    return ["`bt-compile verify examples/pipeline_inspection.bt " + flags + "` (the command `simulate` prints), "
            "bundled engine (explicit-state):", "",
            "| constants | values | reachable states | wall | verdicts |", "|---|---|---|---|---|", *rows, "",
            "Every property has the same verdict with both sets of values." if same else
            f"VERDICTS DIFFER: {verdicts}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--presets", default="nominal,low-battery,buried-gaps,strong-current,restricted-zone")
    ap.add_argument("--big", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--speed-seed", type=int, default=1)
    ap.add_argument("--append", action="store_true", help="append the results to benchmarks/RESULTS.md")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    out = [
        "",
        "## Simulator: the generated pipeline mission, bound and monitored",
        "",
        f"`python benchmarks/sim_campaign.py --seeds {args.seeds} --big {args.big} --jobs {args.jobs}` "
        f"(Python {platform.python_version()}, {os.cpu_count()} cores shared with other work, load "
        f"average {load:.1f} at the start). Both missions run their generated py_trees code through "
        "`examples/pipeline_inspection.sim.toml`, from the one file `examples/pipeline_inspection.bt`: "
        "`flown` with the binding's `[constants]` (LOSS_TICKS 20, SEARCH_TICKS 90, MAX_REACQUISITIONS 5), "
        "`file values` with the file's (3, 4, 2). Values: median [5 %, 95 %].",
        "",
        "### Speed (nominal, seed %d)" % args.speed_seed,
        "",
    ]
    out += speed(args.repeat, args.speed_seed)
    out += ["", f"### Campaigns ({args.seeds} seeds per preset, {args.jobs} processes, no baseline)", ""]
    out += campaigns([p for p in args.presets.split(",") if p], args.seeds, args.jobs)
    if args.big:
        out += ["", f"### A {args.big}-run campaign", ""]
        out += big(args.big, args.jobs)
    out += ["", "### The flown values, verified", ""]
    out += verified()
    out += ["", f"(total {time.perf_counter() - t0:.0f} s)", ""]
    if args.append:
        with open(ROOT / "benchmarks" / "RESULTS.md", "a", encoding="utf-8") as f:
            f.write("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
