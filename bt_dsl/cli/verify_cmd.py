"""`bt-compile verify FILE`: check every spec; one line per property, then counterexamples.

Engines: `bundled` (default; `explicit`, `bmc` force one of its engines) or an external one,
`nusmv` / `nuxmv`, run on the emitted SMV (`--bound K` uses its BMC). Exit codes: 0 all
proved, 1 a property violated (or an input error, or the engine is not installed), 2 an
unknown or unsupported verdict, 3 an internal error (including a counterexample that the
interpreter does not confirm).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from bt_dsl import api
from bt_dsl.cli import EXIT_INPUT, EXIT_INTERNAL, add_constants_option, constants_note, constants_of
from bt_dsl.cli.progress import ProgressLine
from bt_dsl.cli.run_cmd import render_table
from bt_dsl.model.printer import expr as print_expr
from bt_dsl.verify import atoms as A


def add_parser(sub):
    p = sub.add_parser(
        "verify", help="check the mission's specs",
        description="Check every invariant, LTL and CTL spec of a mission (and the built-in "
                    "range_ok) and print one line per property, then the counterexamples.")
    p.add_argument("file", metavar="FILE")
    add_constants_option(p)
    p.add_argument("--engine", default="bundled", choices=(*api.BUNDLED_ENGINES, *api.EXTERNAL_ENGINES),
                   help="bundled (default), explicit, bmc, or an external engine nusmv / nuxmv")
    p.add_argument("--bound", type=int, metavar="K", help="bounded model checking up to K ticks")
    p.add_argument("--timeout", type=float, metavar="S", help="give up after S seconds")
    p.add_argument("--only", nargs="+", metavar="NAME", help="check only these specs")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--junit", metavar="FILE", help="also write a JUnit XML report")
    p.add_argument("--trace-dir", metavar="DIR",
                   help="write each counterexample as NAME.inputs.jsonl (replay it with "
                        "'bt-compile run FILE --inputs') and NAME.trace.jsonl")
    return p


def run(args) -> int:
    from bt_dsl.verify.external import UNCONFIRMED, EngineFailed, EngineNotFound

    if args.bound is not None and args.bound < 0:
        print("bt-compile verify: error: --bound must be >= 0", file=sys.stderr)
        return EXIT_INPUT
    mission = api.load(args.file, constants=constants_of(args))
    try:
        with ProgressLine("verify: ") as progress:
            report = api.verify(mission, engine=args.engine, bound=args.bound, only=args.only,
                                timeout=args.timeout, progress=progress)
    except EngineNotFound as exc:
        print(f"bt-compile verify: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except EngineFailed as exc:
        print(f"bt-compile verify: internal error: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyError as exc:
        print(f"bt-compile verify: error: {exc.args[0]}", file=sys.stderr)
        return EXIT_INPUT
    if args.format == "json":
        print(json.dumps({**report.to_json(), "constants": mission.overridden_json()}, indent=2))
    else:
        note = constants_note(mission.overridden_json())
        if note:
            print(f"{args.file}: {note}")
        print(render_report(report, args.file, mission))
    if args.trace_dir:
        try:
            write_traces(report, Path(args.trace_dir))
        except OSError as exc:
            print(f"bt-compile verify: error: cannot write into {args.trace_dir}: {exc.strerror}",
                  file=sys.stderr)
            return EXIT_INPUT
    if args.junit:
        try:
            Path(args.junit).write_text(junit_xml(report), encoding="utf-8")
        except OSError as exc:
            print(f"bt-compile verify: error: cannot write {args.junit}: {exc.strerror}", file=sys.stderr)
            return EXIT_INPUT
    if any(r.reason.startswith(UNCONFIRMED) for r in report.results):
        print("bt-compile verify: internal error: a counterexample did not replay in the "
              "interpreter (see its reason); please report it", file=sys.stderr)
        return EXIT_INTERNAL
    return report.exit_code


RANGE_MARKED = "> in the margin: the variable assigned out of its range in the next tick"


def render_report(report, file: str, mission=None) -> str:
    """The text report; with `mission`, each counterexample table also shows the spec's
    atoms and marks what the formula mentions (`render_table`)."""
    rows = [("property", "kind", "verdict", "method", "k", "time")]
    for r in report.results:
        k = "" if r.bound is None else str(r.bound)
        rows.append((r.name, r.kind, r.verdict.value, r.method, k, f"{r.time_s:.2f}s"))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    out = [f"{file}: {len(report.results)} properties, engine {report.engine}"]
    states = next((r.states for r in report.results if r.states is not None), None)
    if states is not None:
        out[0] += f", {states} reachable states"
    for row in rows:
        out.append("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    for r in report.results:
        if r.reason and r.verdict.value != "violated":
            out.append(f"  {r.name}: {r.reason}")
    for r in report.results:
        if r.counterexample is None:
            if r.verdict.value == "violated" and r.reason:
                out += ["", f"{r.name} ({r.kind}, {r.source}): {r.reason}"]
            continue
        cex = r.counterexample
        n = len(cex.ticks) - 1
        how = f"{n} tick{'s' if n != 1 else ''}"
        if cex.loop_start is not None:
            how += f", then back to tick {cex.loop_start} forever"
        out += ["", f"counterexample for {r.name} ({r.kind}, {r.source}): {how}"]
        spec = None if mission is None else next((s for s in mission.specs if s.name == r.name), None)
        if spec is not None:
            out.append(f"  formula: {print_expr(spec.formula)}")
        if r.reason:
            out.append(f"  {r.reason}")
        if cex.ticks:
            out.append(_cex_table(mission, spec, r, cex))
    return "\n".join(out)


def _cex_table(mission, spec, r, cex) -> str:
    """The counterexample's table; for a spec, with its atoms (when the replay reproduces
    the counterexample) and its mentions marked; for range_ok, the faulting variable."""
    extra: dict = {"loop_start": cex.loop_start}
    if spec is not None:
        seen = A.mentions(spec)
        extra.update(marked_vars=seen.variables, marked_nodes=seen.nodes)
        values = A.atom_values(mission, spec, cex)
        if values is not None:
            extra["atoms"] = [(A.atom_text(a), v) for a, v in zip(A.spec_atoms(spec), values)]
    elif mission is not None and r.name == "range_ok":
        var = A.faulting_variable(mission, cex)
        if var is not None:
            extra.update(marked_vars=frozenset({var}), marked_legend=RANGE_MARKED)
    return render_table(_Ticks(cex.ticks), **extra)


class _Ticks:
    """What `render_table` reads from a trace: its observations."""

    def __init__(self, ticks):
        self.ticks = list(ticks)

    def observations(self):
        return self.ticks


def _file_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def write_traces(report, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for r in report.results:
        cex = r.counterexample
        if cex is None:
            continue
        base = folder / _file_name(r.name)
        Path(f"{base}.inputs.jsonl").write_text("".join(json.dumps(x) + "\n" for x in cex.inputs),
                                                encoding="utf-8")
        Path(f"{base}.trace.jsonl").write_text("".join(json.dumps(x) + "\n" for x in cex.ticks),
                                               encoding="utf-8")


def junit_xml(report) -> str:
    failures = sum(1 for r in report.results if r.verdict.value == "violated")
    skipped = sum(1 for r in report.results if r.verdict.value in ("unknown", "unsupported"))
    total = sum(r.time_s for r in report.results)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuite name={quoteattr(report.mission)} tests="{len(report.results)}" '
           f'failures="{failures}" skipped="{skipped}" time="{total:.3f}">']
    for r in report.results:
        head = (f'  <testcase classname={quoteattr(report.mission + "." + r.kind)} name={quoteattr(r.name)} '
                f'time="{r.time_s:.3f}"')
        v = r.verdict.value
        if v == "proved":
            out.append(head + "/>")
            continue
        out.append(head + ">")
        what = f"{v} ({r.method}{'' if r.bound is None else f', k={r.bound}'}) at {r.source}"
        detail = r.reason
        if r.counterexample is not None:
            detail = (detail + "\n" if detail else "") + "".join(
                json.dumps(x) + "\n" for x in r.counterexample.inputs)
        if v == "violated":
            out.append(f"    <failure message={quoteattr(what)}>{escape(detail)}</failure>")
        else:
            out.append(f"    <skipped message={quoteattr(what + (': ' + r.reason if r.reason else ''))}/>")
        out.append("  </testcase>")
    out.append("</testsuite>")
    return "\n".join(out) + "\n"
