"""`bt-compile check FILE...`: parse and check missions, print every diagnostic."""

from __future__ import annotations

import json
import sys

from bt_dsl import api
from bt_dsl.cli import EXIT_INPUT, EXIT_OK, add_constants_option, constants_note, constants_of, print_diagnostics


def add_parser(sub):
    p = sub.add_parser("check", help="check that missions are well formed",
                       description="Parse and check .bt files; print all diagnostics, sorted by position.")
    p.add_argument("files", nargs="+", metavar="FILE")
    add_constants_option(p)
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--werror", action="store_true", help="treat warnings as errors")
    return p


def run(args) -> int:
    status = EXIT_OK
    report = []
    constants = constants_of(args)
    for f in args.files:
        mission, diags, text = api.analyse_source(f, constants=constants)
        errors = [d for d in diags if d.is_error or args.werror]
        if errors:
            status = EXIT_INPUT
        if args.format == "json":
            entry = {"file": f, "ok": not errors,
                     "diagnostics": [_diag_json(d) for d in diags]}
            if mission is not None:
                entry["summary"] = api.summary(mission)
                entry["constants"] = mission.overridden_json()
            report.append(entry)
            continue
        print_diagnostics(diags, text)
        warns = sum(1 for d in diags if not d.is_error)
        wtext = f", {warns} warning{'s' if warns != 1 else ''}" if warns else ""
        if mission is not None:
            s = api.summary(mission)
            print(f"{f}: ok: {s['nodes']} nodes, {s['variables']} variables, {s['specs']} specs{wtext}")
            note = constants_note(mission.overridden_json())
            if note:
                print(f"{f}: {note}")
        else:
            n = sum(1 for d in diags if d.is_error)
            print(f"{f}: {n} error{'s' if n != 1 else ''}{wtext}", file=sys.stderr)
    if args.format == "json":
        print(json.dumps(report, indent=2))
    return status


def _diag_json(d) -> dict:
    return {"code": d.code, "severity": d.severity.value, "message": d.message, "hint": d.hint,
            "file": d.span.file, "line": d.span.line, "col": d.span.col,
            "end_line": d.span.end_line, "end_col": d.span.end_col}
