"""Benchmarks of the bundled checker: BehaVerify's binary-tree family, a checklist family,
the reference mission and the reference mission with its timers scaled, optionally with
NuSMV 2.5.4 side by side on the emitted SMV.

    python benchmarks/checker.py                      # print the tables (markdown)
    python benchmarks/checker.py --levels 1-10 --checklist 5,10,20,50 --timers 3:4:2,20:90:5
    python benchmarks/checker.py --nusmv --nusmv-levels 1-7 --nusmv-timeout 300 --nusmv-memory 8000
    python benchmarks/checker.py --write              # replace this script's section of RESULTS.md

Times are wall-clock seconds on this machine, one process. `explore` includes generating
and compiling the mission's tick function; the per-spec columns are the time to decide that
spec on the explored graph, counterexample mapping included. NuSMV times are its own
per-property CPU times (its `time` command), or `timeout` / `memory-out` as they happen.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import bt_dsl  # noqa: E402
from bt_dsl.verify.bundled import make_system  # noqa: E402
from bt_dsl.verify.engine import verify  # noqa: E402
from families import binary_tree_bt, checklist_bt, grid_bt  # noqa: E402

BEGIN = "<!-- checker.py: begin -->"
END = "<!-- checker.py: end -->"


def _ranges(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += range(int(a), int(b) + 1)
        elif part:
            out.append(int(part))
    return out


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def bundled_row(source: str, name: str) -> dict:
    m = bt_dsl.load(source, name=name)
    t0 = time.monotonic()
    report = verify(m)
    total = time.monotonic() - t0
    by = {r.name: r for r in report.results}
    explore = by["range_ok"].time_s
    return {"mission": m, "nodes": len(m.nodes), "report": report, "by": by, "total": total,
            "explore": explore, "states": by["range_ok"].states, "rss": _rss_mb()}


def nusmv_times(m, timeout: float, memory_mb: int) -> dict[str, str]:
    from bt_dsl.verify.external import EngineNotFound, verify_external

    t0 = time.monotonic()
    try:
        rep = verify_external(m, "nusmv", timeout=timeout, memory_mb=memory_mb)
    except EngineNotFound as exc:
        return {"*": f"not installed ({exc})"}
    wall = time.monotonic() - t0
    out = {}
    for r in rep.results:
        if r.verdict.value == "unknown":
            out[r.name] = r.reason.split(":")[0] or "unknown"
        else:
            out[r.name] = f"{r.verdict.value} {r.time_s:.2f}"
    out["*wall"] = f"{wall:.1f}"
    return out


def binary_tree_table(levels: list[int], nusmv: list[int], timeout: float, memory_mb: int) -> list[str]:
    head = ("| L | nodes | states | explore s | LTL s | CTL s | invariant s (cex ticks) | total s | "
            "verdicts | peak RSS MB |")
    rows = [head, "|" + "---|" * 10]
    nrows = ["NuSMV 2.5.4 (BDD mode) on the SMV backend's output of the same missions: verdict and "
             "NuSMV's own CPU seconds per property; wall = the whole `verify_external` run "
             "(emitting, NuSMV, replaying the counterexample in the interpreter). One NuSMV process "
             "checks all the properties of a level, so `time limit` (the `--nusmv-timeout`) leaves every "
             "property of that level undecided.", "",
             "| L | NuSMV LTL | NuSMV CTL | NuSMV invariant | NuSMV wall s |", "|---|---|---|---|---|"]
    for level in levels:
        row = bundled_row(binary_tree_bt(level), f"binary_tree_{level}.bt")
        by = row["by"]
        ltl, ctl, inv = by["stays_at_max"], by["stays_at_max_ctl"], by["below_max"]
        k = len(inv.counterexample.ticks) - 1 if inv.counterexample else "-"
        verdicts = f"{ltl.verdict.value}/{ctl.verdict.value}/{inv.verdict.value}"
        rows.append(f"| {level} | {row['nodes']} | {row['states']} | {row['explore']:.2f} | "
                    f"{ltl.time_s:.3f} | {ctl.time_s:.3f} | {inv.time_s:.3f} ({k}) | "
                    f"{row['total']:.2f} | {verdicts} | {row['rss']:.0f} |")
        print(rows[-1], file=sys.stderr)
        if level in nusmv:
            t = nusmv_times(row["mission"], timeout, memory_mb)
            nrows.append(f"| {level} | {t.get('stays_at_max', t.get('*', '-'))} | "
                         f"{t.get('stays_at_max_ctl', '-')} | {t.get('below_max', '-')} | {t.get('*wall', '-')} |")
            print(nrows[-1], file=sys.stderr)
    return rows + ([""] + nrows if nusmv else [])


def checklist_table(sizes: list[int]) -> list[str]:
    rows = ["| n | nodes | states | explore s | CTL s | invariant s | LTL s | total s | verdicts |",
            "|" + "---|" * 9]
    for n in sizes:
        row = bundled_row(checklist_bt(n), f"checklist_{n}.bt")
        by = row["by"]
        c, i, l_ = by["can_finish"], by["finish_after_last"], by["finishes"]
        rows.append(f"| {n} | {row['nodes']} | {row['states']} | {row['explore']:.3f} | {c.time_s:.3f} | "
                    f"{i.time_s:.3f} | {l_.time_s:.3f} | {row['total']:.2f} | "
                    f"{c.verdict.value}/{i.verdict.value}/{l_.verdict.value} |")
        print(rows[-1], file=sys.stderr)
    return rows


def grid_table(sizes: list[int]) -> list[str]:
    rows = ["| n | states | explore s | states/s | invariant s | LTL s | peak RSS MB |", "|" + "---|" * 7]
    for n in sizes:
        row = bundled_row(grid_bt(n), f"grid_{n}.bt")
        by = row["by"]
        rate = row["states"] / row["explore"] if row["explore"] else 0
        rows.append(f"| {n} | {row['states']} | {row['explore']:.1f} | {rate:.0f} | {by['in_range'].time_s:.2f} | "
                    f"{by['back_to_zero'].time_s:.2f} | {row['rss']:.0f} |")
        print(rows[-1], file=sys.stderr)
    return rows


def pipeline_table() -> list[str]:
    path = HERE.parent / "examples" / "pipeline_inspection.bt"
    row = bundled_row(path.read_text(encoding="utf-8"), "examples/pipeline_inspection.bt")
    t0 = time.monotonic()
    make_system(row["mission"])
    compile_s = time.monotonic() - t0
    rows = [f"{row['states']} reachable states, {row['nodes']} nodes; exploration "
            f"{row['explore']:.2f} s (of which generating and compiling the tick function "
            f"{compile_s:.2f} s); all properties {row['total']:.2f} s.", "",
            "| property | kind | verdict | k | s |", "|---|---|---|---|---|"]
    for r in row["report"].results:
        rows.append(f"| {r.name} | {r.kind} | {r.verdict.value} | {'' if r.bound is None else r.bound} | "
                    f"{r.time_s:.3f} |")
    return rows


#: (LOSS_TICKS, SEARCH_TICKS, MAX_REACQUISITIONS): the file's values first, the values its
#: simulator binding flies last (examples/pipeline_inspection.sim.toml, [constants])
PIPELINE_TIMERS = [(3, 4, 2), (5, 8, 2), (10, 15, 3), (10, 45, 4), (20, 45, 5), (20, 90, 5)]


def pipeline_timers_table(scales: list[tuple[int, int, int]], nusmv: bool, timeout: float,
                          memory_mb: int) -> list[str]:
    """The reference mission with its timers scaled by `-D` (the same file, other bounds):
    how the reachable space and the checkers' times grow with the bounds."""
    path = HERE.parent / "examples" / "pipeline_inspection.bt"
    rows = ["| LOSS, SEARCH, MAX_REACQ | states | explore s | all properties s | verdicts (proved/violated/other) "
            "| peak RSS MB | NuSMV wall s | NuSMV agrees |", "|" + "---|" * 8]
    for loss, search, reacq in scales:
        consts = {"LOSS_TICKS": loss, "SEARCH_TICKS": search, "MAX_REACQUISITIONS": reacq}
        m = bt_dsl.load(path, constants=consts)
        t0 = time.monotonic()
        report = verify(m)
        total = time.monotonic() - t0
        by = {r.name: r for r in report.results}
        counts = [sum(r.verdict.value == v for r in report.results) for v in ("proved", "violated")]
        other = len(report.results) - sum(counts)
        ns_wall, agree = "-", "-"
        if nusmv:
            t = nusmv_times(m, timeout, memory_mb)
            if "*" in t:
                ns_wall, agree = t["*"], "-"
            else:
                ns_wall = t["*wall"]
                verdicts = ("proved", "violated")
                undecided = [n for n in by if n in t and not t[n].startswith(verdicts)]
                differ = [n for n, r in by.items() if n in t and t[n].startswith(verdicts)
                          and not t[n].startswith(r.verdict.value)]
                agree = ("NO: " + ", ".join(differ) if differ else
                         f"yes ({len(undecided)} undecided by NuSMV: {t[undecided[0]]})" if undecided else "yes")
        rows.append(f"| {loss}, {search}, {reacq} | {by['range_ok'].states} | {by['range_ok'].time_s:.2f} | "
                    f"{total:.2f} | {counts[0]}/{counts[1]}/{other} | {_rss_mb():.0f} | {ns_wall} | {agree} |")
        print(rows[-1], file=sys.stderr)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--levels", default="1-10")
    ap.add_argument("--checklist", default="5,10,20,30,40,50")
    ap.add_argument("--grid", default="100,300", help="grid sizes (state-space scaling)")
    ap.add_argument("--nusmv", action="store_true", help="also run NuSMV on the emitted SMV")
    ap.add_argument("--nusmv-levels", default="1-7", help="binary-tree levels to run NuSMV on")
    ap.add_argument("--nusmv-timeout", type=float, default=120.0)
    ap.add_argument("--nusmv-memory", type=int, default=8000, help="MB")
    ap.add_argument("--timers", default="", help="pipeline timer scales LOSS:SEARCH:REACQ,... (default: a built-in list)")
    ap.add_argument("--write", action="store_true", help="update this section of RESULTS.md")
    ap.add_argument("--symbolic", action="store_true",
                    help="also run benchmarks/symbolic.py (the symbolic engines; its own RESULTS.md section)")
    args = ap.parse_args(argv)
    import platform

    out = [BEGIN, "## Bundled checker: explicit-state engine (`benchmarks/checker.py`)", "",
           f"Run on {platform.machine()} Python {platform.python_version()}, "
           f"{time.strftime('%Y-%m-%d')}; wall-clock seconds; load average at the start "
           f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (other work shares the machine).", "",
           "### BehaVerify binary tree (issue 4): LTL and CTL proved, invariant violated", "",
           *binary_tree_table(_ranges(args.levels), _ranges(args.nusmv_levels) if args.nusmv else [],
                              args.nusmv_timeout, args.nusmv_memory), "",
           "### Checklist (n steps in a sequence with memory; all specs proved)", "",
           *checklist_table(_ranges(args.checklist)), "",
           "### Reference mission `examples/pipeline_inspection.bt`", "", *pipeline_table(), "",
           "### The reference mission with its timers scaled (`-D`), NuSMV side by side", "",
           "The same file, verified with `-D LOSS_TICKS=.. -D SEARCH_TICKS=.. -D MAX_REACQUISITIONS=..`; "
           "the first row is the file's values, the last the values its simulator binding flies. "
           "NuSMV 2.5.4 runs on the emitted SMV (wall: emit, NuSMV with its .ord order, replay of "
           "every counterexample); `agrees`: the same verdict on every property.", "",
           *pipeline_timers_table(PIPELINE_TIMERS if not args.timers else
                                  [tuple(int(x) for x in t.split(":")) for t in args.timers.split(",")],
                                  args.nusmv, args.nusmv_timeout, args.nusmv_memory), "",
           "### State-space scaling (grid: two counters, shallow tree) and the explicit engine's limit", "",
           *grid_table(_ranges(args.grid)), "",
           "Peak RSS is the process's, so it grows over the table. The rate (11,000-15,000 "
           "states/s) and about 1 KB per explored state set `bundled.DEFAULT_MAX_STATES` = "
           "500,000: some 40 s and under 1 GB of exploration before `bundled` hands the "
           "undecided properties to the symbolic engines.", "", END]
    text = "\n".join(out) + "\n"
    print(text)
    if args.write:
        path = HERE / "RESULTS.md"
        old = path.read_text(encoding="utf-8") if path.exists() else "# Benchmark results\n\n"
        if BEGIN in old and END in old:
            new = old[: old.index(BEGIN)] + text + old[old.index(END) + len(END) + 1:]
        else:
            new = old.rstrip("\n") + "\n\n" + text
        path.write_text(new, encoding="utf-8")
    if args.symbolic:
        import symbolic

        symbolic.main(["--write"] if args.write else [])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
