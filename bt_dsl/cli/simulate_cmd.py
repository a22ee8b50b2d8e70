"""`bt-compile simulate FILE`: fly the mission's generated py_trees code on the simulated AUV.

One run prints the mission metrics (docs/simulator.md), the runtime monitors' verdicts on
the mission's specs and assumptions, and optionally writes a plan-view PNG (`--plot`) and
the run's JSON-lines log (`--log`). `--runs N` runs a Monte-Carlo campaign over seeds
S..S+N-1 in `--jobs` processes, with a progress bar on a terminal and a summary table
(median and 5-95 % of each metric). The binding defaults to `<mission>.sim.toml` next to the
`.bt` file. Exit codes: 0 all good; 1 an input error (mission, binding, scenario), or a
monitor violation of a spec that should hold, a broken assumption, a mission fault or a
safety event; 3 a run that crashed.
"""

from __future__ import annotations

import json
import math
import sys
import time

from bt_dsl import api
from bt_dsl.cli import EXIT_INPUT, EXIT_INTERNAL, EXIT_OK, add_constants_option, constants_note, constants_of
from bt_dsl.model.printer import value_text


def add_parser(sub):
    p = sub.add_parser(
        "simulate", help="run the generated mission on the simulated vehicle",
        description="Run the mission's generated py_trees code on the reference AUV simulator "
                    "(LAUV, side-scan sonar, detector) through its binding, with runtime "
                    "monitors of its specs and assumptions. One run: metrics, monitors, "
                    "plot, log. --runs N: a Monte-Carlo campaign with a summary table.")
    p.add_argument("file", metavar="FILE")
    add_constants_option(p)
    p.add_argument("--scenario", default="nominal", metavar="FILE|PRESET",
                   help=f"a scenario file (.toml, .json) or a preset: {', '.join(api.SIM_PRESETS)} "
                        "(default nominal)")
    p.add_argument("--binding", metavar="FILE", help="the binding (default: FILE's stem + .sim.toml)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the preset's scenario and of the run's noise (default 0); "
                        "with --runs, the first seed")
    p.add_argument("--runs", type=int, metavar="N", help="a campaign of N runs (seeds S..S+N-1)")
    p.add_argument("--jobs", type=int, default=2, metavar="J", help="parallel processes (default 2)")
    p.add_argument("--duration", type=float, metavar="S", help="simulated seconds at most")
    p.add_argument("--no-baseline", action="store_true",
                   help="skip the lawnmower survey (no efficiency metrics; faster)")
    p.add_argument("--plot", metavar="PNG", help="write the plan view of the run")
    p.add_argument("--log", metavar="JSONL", help="write the run's log (JSON lines)")
    p.add_argument("--format", choices=("text", "json"), default="text")
    return p


def _error(msg: str) -> int:
    print(f"bt-compile simulate: error: {msg}", file=sys.stderr)
    return EXIT_INPUT


def run(args) -> int:
    if args.runs is not None and args.runs < 1:
        return _error("--runs must be >= 1")
    if args.jobs < 1:
        return _error("--jobs must be >= 1")
    if args.duration is not None and not args.duration > 0:
        return _error("--duration must be > 0")
    if args.runs is not None and (args.plot or args.log):
        return _error("--plot and --log are for one run; drop --runs (pick the run with --seed)")
    # the binding's [constants] and -D (which wins) give the values the mission flies with
    bound = api.bind(args.file, args.binding, constants=constants_of(args))
    if args.runs is None:
        return _one(args, bound)
    return _campaign(args, bound)


# ---------------------------------------------------------------- one run


def _one(args, bound) -> int:
    run = api.simulate(bound, args.scenario, seed=args.seed, duration=args.duration,
                       baseline=not args.no_baseline)
    outputs = {}
    try:
        if args.plot:
            outputs["plot"] = str(run.plot(args.plot))
        if args.log:
            run.log.write(args.log)
            outputs["log"] = args.log
    except OSError as exc:
        return _error(f"cannot write {exc.filename}: {exc.strerror}")
    if args.format == "json":
        print(json.dumps({**run.to_json(), "outputs": outputs}, indent=2, default=_json_default))
    else:
        print(render_run(run, args.file))
        for what, path in outputs.items():
            print(f"wrote {what} {path}")
    return EXIT_OK if run.ok else EXIT_INPUT


def _json_default(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    raise TypeError(type(x).__name__)


def _f(x, fmt: str = ".1f", unit: str = "") -> str:
    if x is None:
        return "-"
    return f"{x:{fmt}}{unit}"


def metric_rows(m, extra: dict) -> list[tuple[str, str]]:
    """The metrics of docs/simulator.md, numbered as there, as (label, value) rows."""
    lost = m.reacquisition_time_lost_mean_s
    rows = [
        ("1. detected length", f"{m.detected_pct:.1f} %"),
        ("2. camera-inspected length", f"{m.inspected_pct:.1f} %"),
        ("3. first detection (time / distance)",
         f"{_f(m.time_to_first_detection_s, '.0f', ' s')} / {_f(m.distance_to_first_detection_m, '.0f', ' m')}"),
        ("4. cross-track error tracking (mean / p95)",
         f"{_f(m.cross_track_mean_m, '.2f')} / {_f(m.cross_track_p95_m, '.2f', ' m')}"),
        ("5. recorded points (error mean / p95)",
         f"{m.recorded_points} ({_f(m.recorded_error_mean_m, '.2f')} / {_f(m.recorded_error_p95_m, '.2f', ' m')})"),
        ("6. energy", f"{m.energy_wh:.0f} Wh ({m.energy_pct:.1f} % of the battery)"),
        ("   path length", f"{m.path_length_m / 1000:.2f} km"),
        ("   duration", f"{m.duration_s:.0f} s ({m.duration_s / 3600:.2f} h)"),
        ("7. re-acquisitions", f"{m.reacquisitions} of {m.gaps} burial gaps"
         + (f" ({lost:.0f} s lost on average)" if lost is not None else "")),
        ("8. false segments", f"{m.false_segments} ({m.false_points} recorded points > 10 m off the pipe)"),
        ("9. safety events", f"{m.low_altitude_events + m.zone_entries + int(m.battery_low_unhandled)} "
         f"(low altitude {m.low_altitude_events}, zone entries {m.zone_entries}, battery low "
         f"unhandled {'yes' if m.battery_low_unhandled else 'no'})"),
        ("   monitor violations", f"{extra.get('monitor_violations', 0)} (expected ones: "
         f"{extra.get('expected_violations', 0)}); assumption violations "
         f"{extra.get('assumption_violations', 0)}; faults {extra.get('mission_faults', 0)}"),
    ]
    if m.efficiency_time is not None:
        rows.append(("10. efficiency vs lawnmower (dist / time / energy)",
                     f"{_f(m.efficiency_distance, '.1f', 'x')} / {_f(m.efficiency_time, '.1f', 'x')} / "
                     f"{_f(m.efficiency_energy, '.1f', 'x')} (survey {m.survey_distance_m / 1000:.1f} km, "
                     f"{m.survey_duration_s / 3600:.2f} h)"))
    else:
        rows.append(("10. efficiency vs lawnmower", "- (--no-baseline)"))
    return rows


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...] | None = None) -> str:
    allrows = ([header] if header else []) + rows
    widths = [max(len(r[i]) for r in allrows) for i in range(len(allrows[0]))]
    out = []
    for k, r in enumerate(allrows):
        out.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if header and k == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)


def flown_lines(constants: dict, file: str) -> list[str]:
    """The constants flown with other values than the file's (`Mission.overridden_json()`),
    and the command that verifies the model with exactly those values."""
    note = constants_note(constants)
    if note is None:
        return []
    flags = " ".join(f"-D {k}={value_text(c['value'])}" for k, c in constants.items())
    return [note, f"  verified by: bt-compile verify {file} {flags}"]


def render_run(run, file: str) -> str:
    m = run.metrics
    sim_t = run.log.ticks[-1]["t"] if run.log.ticks else 0.0
    factor = sim_t / run.wall_s if run.wall_s > 0 else math.inf
    lines = [
        f"{file} in scenario {run.scenario.name} (seed {run.seed}): {sim_t:.0f} s simulated in "
        f"{run.wall_s:.2f} s ({factor:.0f}x real time), {run.run_metrics['ticks']} ticks of "
        f"{run.bound.params.runner.tick_period:g} s",
        f"binding {run.bound.binding.source}; generated code {run.bound.package.name}",
        *flown_lines(run.bound.mission.overridden_json(), file),
        "",
        _table(metric_rows(m, run.run_metrics), ("metric", "value")),
        "",
        render_monitor(run.monitor),
    ]
    verdict = "ok" if run.ok else "NOT OK"
    lines.append("")
    lines.append(f"{verdict}: " + ("no monitor violation, assumption break, fault or safety event"
                                   if run.ok else _why(run)))
    return "\n".join(lines)


def _why(run) -> str:
    r, m = run.monitor, run.metrics
    parts = []
    if r.violations:
        parts.append(f"{r.violations} monitor violation(s)")
    if r.assumption_violations:
        parts.append(f"{r.assumption_violations} tick(s) breaking the model's environment")
    if r.faults:
        parts.append("a mission fault")
    if not m.safe:
        parts.append("a safety event")
    return ", ".join(parts)


def _when(e) -> str:
    t = "state 0" if e.tick == 0 else f"tick {e.tick} (t = {e.time:.0f} s)"
    return t + (f" {e.vehicle.describe()}" if e.vehicle is not None and e.tick > 0 else "")


def render_monitor(report) -> str:
    rows = []
    for s in report.specs:
        if not s.monitored:
            result = f"not monitored: {s.reason}"
        elif not s.violated:
            result = "held" + (" (declared violated in the model; not on this run)" if s.expected else "")
        else:
            first = s.episodes[0]
            n = len(s.episodes)
            ticks = sum(e.ticks for e in s.episodes)
            result = (f"{'violated, as expected' if s.expected else 'VIOLATED'}: {n} episode(s), "
                      f"{ticks} tick(s); first at {_when(first)}")
        rows.append((s.name, s.kind.value + ("" if s.kind.value == s.monitorability.value or not s.monitored
                                             else f" ({s.monitorability.value})"), result))
    out = ["monitors (the specs on this run's trace)", _table(rows, ("spec", "kind", "result"))]
    if report.findings:
        out.append("")
        out.append("the simulated world broke the model / the mission faulted:")
        for f in report.findings:
            e = f.episode
            out.append(f"  {f.kind.value}: {e.ticks} tick(s) from {_when(e)}: {e.detail}")
    return "\n".join(out)


# ---------------------------------------------------------------- campaigns

SUMMARY_METRICS = (
    ("detected_pct", "detected length %"),
    ("inspected_pct", "camera-inspected length %"),
    ("time_to_first_detection_s", "time to first detection s"),
    ("distance_to_first_detection_m", "distance to first detection m"),
    ("cross_track_mean_m", "cross-track error mean m"),
    ("cross_track_p95_m", "cross-track error p95 m"),
    ("recorded_error_mean_m", "recorded point error mean m"),
    ("energy_wh", "energy Wh"),
    ("energy_pct", "energy % of battery"),
    ("path_length_m", "path length m"),
    ("duration_s", "duration s"),
    ("reacquisitions", "re-acquisitions"),
    ("reacquisition_time_lost_mean_s", "time lost per gap s"),
    ("false_segments", "false segments"),
    ("safe", "safe (share of runs)"),
    ("monitor_violations", "monitor violations"),
    ("expected_violations", "expected violations"),
    ("assumption_violations", "assumption violations"),
    ("efficiency_distance", "efficiency (distance)"),
    ("efficiency_time", "efficiency (time)"),
    ("efficiency_energy", "efficiency (energy)"),
)


class Progress:
    """A progress bar on stderr when it is a terminal; silent otherwise."""

    def __init__(self, total: int, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.total = total
        self.t0 = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def __call__(self, done: int, total: int, result) -> None:
        if not self.tty:
            return
        width = 30
        fill = round(width * done / max(total, 1))
        el = time.perf_counter() - self.t0
        eta = el / done * (total - done) if done else 0.0
        self.stream.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{total} runs  "
                          f"{el:5.0f} s elapsed, {eta:4.0f} s left ")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


def _campaign(args, bound) -> int:
    seeds = range(args.seed, args.seed + args.runs)
    report = api.simulate_campaign(bound, args.scenario, None, seeds, jobs=args.jobs,
                                   progress=Progress(args.runs), duration=args.duration,
                                   baseline=not args.no_baseline)
    if args.format == "json":
        print(json.dumps(report.to_json(), indent=2, default=_json_default))
    else:
        print(render_campaign(report, args.file))
    if report.result.failures:
        first = next(r for r in report.result.runs if r.error)
        print(f"bt-compile simulate: internal error: {report.result.failures} run(s) crashed; seed "
              f"{first.seed}:\n{first.error}", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_OK if report.ok else EXIT_INPUT


def render_campaign(report, file: str) -> str:
    r = report.result
    rows = []
    for key, label in SUMMARY_METRICS:
        s = r.summary.get(key)
        if s is None:
            continue
        rows.append((label, f"{s.median:.4g}", f"{s.p5:.4g}", f"{s.p95:.4g}", str(s.n)))
    n = len(r.runs)
    lines = [
        f"{file} in scenario {report.scenario}: {n} runs (seeds {report.seeds[0]}..{report.seeds[-1]}) "
        f"in {report.wall_s:.1f} s on {report.jobs} process(es)",
        *flown_lines(report.constants, file),
        "",
        _table(rows, ("metric", "median", "5 %", "95 %", "runs")),
        "",
        f"failures (crashed runs) {r.failures}; unsafe runs {r.unsafe}; runs with monitor "
        f"violations {report.runs_with_violations}; with assumption violations "
        f"{report.runs_with_assumption_violations}; with faults {report.runs_with_faults}",
    ]
    return "\n".join(lines)
