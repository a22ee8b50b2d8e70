"""Benchmarks of the symbolic engines (`bt_dsl.verify.symbolic`): BMC, k-induction, PDR,
LTL (lasso BMC, liveness-to-safety), with both value encodings side by side.

    python benchmarks/symbolic.py                  # print the tables (markdown)
    python benchmarks/symbolic.py --write          # replace this script's section of RESULTS.md
    python benchmarks/symbolic.py --levels 4-10 --bmc-seconds 60

Tables: (1) the reference mission, every property with each encoding; (2) BehaVerify's
binary tree, the whole check of the false invariant (its counterexample has 2^L ticks) and
the LTL proof, per encoding; (3) how deep plain BMC gets on that invariant in a fixed time
(the symbolic engines' known weakness on deep, narrow state spaces, which the explicit
engine handles). Wall-clock seconds on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

import bt_dsl  # noqa: E402
from bt_dsl.verify.symbolic import DEFAULT_ENCODING, Encoding, check_invariant, check_ltl, check_range, check_spec  # noqa: E402,E501
from bt_dsl.verify.symbolic.encode import SymbolicMission, mission_ts  # noqa: E402
from bt_dsl.verify.symbolic.safety import SafetyChecker  # noqa: E402
from families import binary_tree_bt  # noqa: E402

BEGIN = "<!-- symbolic.py: begin -->"
END = "<!-- symbolic.py: end -->"
ENCODINGS = (Encoding.INT, Encoding.BV)


def _ranges(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += range(int(a), int(b) + 1)
        elif part:
            out.append(int(part))
    return out


def _cell(r) -> str:
    k = "" if r.bound is None else f" k={r.bound}"
    return f"{r.verdict.value} {r.method}{k} {r.time_s:.2f}"


def pipeline_table(timeout: float) -> list[str]:
    path = HERE.parent / "examples" / "pipeline_inspection.bt"
    m = bt_dsl.load(path)
    rows = ["| property | kind | " + " | ".join(f"{e.value}: verdict method k s" for e in ENCODINGS) + " |",
            "|---|---|" + "---|" * len(ENCODINGS)]
    totals = {e: 0.0 for e in ENCODINGS}
    inv_totals = {e: 0.0 for e in ENCODINGS}
    results = {}
    for e in ENCODINGS:
        results[e] = [check_range(m, timeout=timeout, encoding=e)]
        results[e] += [check_spec(m, s, timeout=timeout, encoding=e) for s in m.specs if s.kind.value != "ctl"]
    for i, r0 in enumerate(results[ENCODINGS[0]]):
        cells = []
        for e in ENCODINGS:
            r = results[e][i]
            totals[e] += r.time_s
            if r.kind == "invariant":
                inv_totals[e] += r.time_s
            cells.append(_cell(r))
        rows.append(f"| {r0.name} | {r0.kind} | " + " | ".join(cells) + " |")
        print(rows[-1], file=sys.stderr)
    rows.append("| **total: all properties (invariants and range_ok)** | | " + " | ".join(
        f"{totals[e]:.1f} s ({inv_totals[e]:.1f} s)" for e in ENCODINGS) + " |")
    a, b = ENCODINGS
    rows += ["", f"Invariants and `range_ok`: {a.value} {inv_totals[a]:.1f} s, {b.value} {inv_totals[b]:.1f} s "
             f"({inv_totals[a] / max(inv_totals[b], 1e-9):.1f}x); all properties: {a.value} {totals[a]:.1f} s, "
             f"{b.value} {totals[b]:.1f} s. The default encoding is `{DEFAULT_ENCODING.value}`."]
    return rows


def tree_table(levels: list[int], timeout: float) -> list[str]:
    rows = ["| L | nodes | " + " | ".join(f"{e.value}: invariant (cex ticks) s | {e.value}: LTL s" for e in ENCODINGS)
            + " |", "|---|---|" + "---|---|" * len(ENCODINGS)]
    for level in levels:
        m = bt_dsl.load(binary_tree_bt(level))
        cells = []
        for e in ENCODINGS:
            inv = check_invariant(m, "below_max", bound=2 ** level + 1, timeout=timeout, encoding=e)
            ltl = check_ltl(m, "stays_at_max", timeout=timeout, encoding=e)
            cells += [f"{inv.verdict.value} ({inv.bound}) {inv.time_s:.1f}", f"{ltl.verdict.value} {ltl.time_s:.1f}"]
        rows.append(f"| {level} | {len(m.nodes)} | " + " | ".join(cells) + " |")
        print(rows[-1], file=sys.stderr)
    return rows


def bmc_depth_table(levels: list[int], seconds: float, encodings) -> list[str]:
    rows = ["| L | nodes | cex ticks needed | encoding | build s | BMC depth reached in "
            f"{seconds:.0f} s | found |", "|---|---|---|---|---|---|---|"]
    for level in levels:
        m = bt_dsl.load(binary_tree_bt(level))
        for e in encodings:
            t0 = time.monotonic()
            sm = SymbolicMission(m, e)
            build = time.monotonic() - t0
            c = sm.c
            bad = c.and_(sm.started.cur, c.not_(sm.predicate(m.specs[-1].formula)))
            ck = SafetyChecker(mission_ts(sm), bad, timeout=seconds, induction=False)
            t1 = time.monotonic()
            out = ck.run(2 ** level + 1)
            found = f"yes, {out.k} ticks in {time.monotonic() - t1:.1f} s" if out.status == "violated" else "no"
            depth = out.k if out.status == "violated" else max(out.depth, 0)
            rows.append(f"| {level} | {len(m.nodes)} | {2 ** level} | {e.value} | {build:.1f} | {depth} | {found} |")
            print(rows[-1], file=sys.stderr)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--timeout", type=float, default=60.0, help="per property")
    ap.add_argument("--tree-levels", default="1-4")
    ap.add_argument("--levels", default="4,6,8,10", help="binary-tree levels for the BMC depth table")
    ap.add_argument("--bmc-seconds", type=float, default=60.0)
    ap.add_argument("--write", action="store_true", help="update this section of RESULTS.md")
    args = ap.parse_args(argv)
    out = [BEGIN, "## Bundled checker: symbolic engines (`benchmarks/symbolic.py`)", "",
           f"Run on {platform.machine()} Python {platform.python_version()}, z3 via pysmt 0.9.6, "
           f"{time.strftime('%Y-%m-%d')}; wall-clock seconds, time limit {args.timeout:.0f} s per "
           f"property; load average at the start {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores "
           f"(other work shares the machine, so single numbers move by 2x between runs).", "",
           "Cells: verdict, method (`k-induction`/`pdr`/`bmc`/`ltl-bmc`/`liveness-to-safety`), "
           "k (the proof's k, PDR's frames, or the counterexample's ticks), seconds.", "",
           "### Reference mission `examples/pipeline_inspection.bt`, both encodings", "",
           *pipeline_table(args.timeout), "",
           "### BehaVerify binary tree: the whole check, both encodings", "",
           *tree_table(_ranges(args.tree_levels), args.timeout), "",
           "### BehaVerify binary tree: how deep plain BMC gets on the false invariant", "",
           *bmc_depth_table(_ranges(args.levels), args.bmc_seconds, ENCODINGS), "", END]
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
