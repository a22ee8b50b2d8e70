"""`bt-compile build FILE -o DIR`: check, verify with the bundled checker, and emit every
backend in one go, with one summary. The CI entry point for a mission.

What lands in DIR: `verify.json` (the verification report), `traces/` (every
counterexample as an input trace that `bt-compile run --inputs` replays, and its trace),
and one folder per backend target (`smv/`, `py_trees/`, `cpp/`, ...). A target that cannot
express the mission (BT.CPP XML has no py_trees-like parallel, say) is listed as skipped
with its reason; that is not a failure.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from bt_dsl import api
from bt_dsl.backends import TARGETS
from bt_dsl.cli import (EXIT_INPUT, EXIT_OK, EXIT_UNKNOWN, add_constants_option, constants_note,
                        constants_of, print_diagnostics)
from bt_dsl.cli.progress import ProgressLine
from bt_dsl.cli.verify_cmd import render_report, write_traces
from bt_dsl.errors import BtError
from bt_dsl.verify.result import Verdict


def add_parser(sub):
    p = sub.add_parser(
        "build", help="check, verify and emit every backend in one go",
        description="Check the mission, verify every property with the bundled checker, and "
                    "emit every backend target into DIR; print one summary.")
    p.add_argument("file", metavar="FILE")
    add_constants_option(p)
    p.add_argument("-o", "--output", metavar="DIR", default="build", help="output folder (default: build)")
    p.add_argument("--engine", default="bundled", help="verification engine (default: bundled)")
    p.add_argument("--timeout", type=float, metavar="S", help="verification time limit per property")
    p.add_argument("--targets", nargs="+", metavar="TARGET", choices=sorted(TARGETS),
                   help=f"backends to emit (default: all of {', '.join(sorted(TARGETS))})")
    p.add_argument("--expect-violated", nargs="+", default=[], metavar="NAME",
                   help="specs that are known to be violated (documented counterexamples): their "
                        "violation does not fail the build, but their proof does")
    p.add_argument("-v", "--verbose", action="store_true", help="print the counterexamples too")
    return p


def run(args) -> int:
    t0 = time.perf_counter()
    mission, diags, text = api.analyse_source(args.file, constants=constants_of(args))
    print_diagnostics(diags, text)
    if mission is None:
        print(f"{args.file}: check failed; nothing verified or emitted", file=sys.stderr)
        return EXIT_INPUT
    s = api.summary(mission)
    print(f"check   ok: {s['nodes']} nodes, {s['variables']} variables, {s['specs']} specs")
    note = constants_note(mission.overridden_json())
    if note:
        print(f"        {note}")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)

    with ProgressLine("verify: ") as progress:
        report = api.verify(mission, engine=args.engine, timeout=args.timeout, progress=progress)
    (out / "verify.json").write_text(json.dumps({**report.to_json(), "constants": mission.overridden_json()}, indent=2) + "\n", encoding="utf-8")
    write_traces(report, out / "traces")
    expected = set(args.expect_violated)
    unknown_names = expected - {r.name for r in report.results}
    if unknown_names:
        print(f"bt-compile build: error: --expect-violated names no spec: {', '.join(sorted(unknown_names))}",
              file=sys.stderr)
        return EXIT_INPUT
    counts: dict[str, int] = {}
    surprises = []
    for r in report.results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
        if r.name in expected and r.verdict is not Verdict.VIOLATED:
            surprises.append(f"{r.name} was expected to be violated but is {r.verdict.value}")
    if args.verbose:
        print(render_report(report, args.file, mission))
    else:
        for r in report.results:
            note = " (expected)" if r.name in expected and r.verdict is Verdict.VIOLATED else ""
            k = f" k={r.bound}" if r.bound is not None else ""
            print(f"  {r.verdict.value:<11} {r.name} [{r.kind}, {r.method}{k}]{note}")
    verdicts = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
    print(f"verify  {verdicts}; counterexamples in {out / 'traces'}")

    emitted, skipped = [], []
    for target in args.targets or sorted(TARGETS):
        try:
            files = api.emit(mission, target)
        except BtError as exc:
            first = exc.diagnostics[0] if exc.diagnostics else None
            skipped.append(f"{target} ({first.message if first else 'unsupported'})")
            continue
        for name, body in files.items():
            path = out / target / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(body, encoding="utf-8")
        emitted.append(f"{target} ({len(files)} file{'s' if len(files) != 1 else ''})")
    print(f"emit    {', '.join(emitted) or 'nothing'}" + (f"; skipped: {'; '.join(skipped)}" if skipped else ""))

    violated = [r.name for r in report.results if r.verdict is Verdict.VIOLATED and r.name not in expected]
    undecided = [r.name for r in report.results if r.verdict in (Verdict.UNKNOWN, Verdict.UNSUPPORTED)]
    for s_ in surprises:
        print(f"build: {s_}", file=sys.stderr)
    status = EXIT_OK
    if violated or surprises:
        status = EXIT_INPUT
    elif undecided:
        status = EXIT_UNKNOWN
    word = {EXIT_OK: "ok", EXIT_INPUT: "FAILED", EXIT_UNKNOWN: "UNDECIDED"}[status]
    detail = ""
    if violated:
        detail = f": violated {', '.join(violated)}"
    elif undecided:
        detail = f": undecided {', '.join(undecided)}"
    print(f"build   {word} in {time.perf_counter() - t0:.1f}s -> {out}{detail}")
    return status
