"""`bt-compile emit TARGET FILE -o DIR`: generate code or a model for one backend target."""

from __future__ import annotations

import sys
from pathlib import Path

from bt_dsl import api
from bt_dsl.backends import TARGETS
from bt_dsl.cli import EXIT_INPUT, EXIT_OK, add_constants_option, constants_of


def add_parser(sub):
    p = sub.add_parser(
        "emit", help="generate the files of one backend target",
        description="Generate the files of one backend target (one of: "
                    f"{', '.join(sorted(TARGETS))}) from a checked mission into a directory.")
    p.add_argument("target", metavar="TARGET", choices=sorted(TARGETS),
                   help=f"one of {', '.join(sorted(TARGETS))}")
    p.add_argument("file", metavar="FILE")
    add_constants_option(p)
    p.add_argument("-o", "--output", metavar="DIR", default=".",
                   help="directory for the generated files (created if needed; default: .)")
    p.add_argument("-O", "--option", action="append", default=[], metavar="KEY=VALUE",
                   help="a backend setting, e.g. -O observe=all for smv (repeatable)")
    p.add_argument("--stdout", action="store_true", help="print the files instead of writing them")
    return p


def run(args) -> int:
    extra = {}
    for opt in args.option:
        key, sep, value = opt.partition("=")
        if not sep or not key:
            print(f"bt-compile emit: error: -O expects KEY=VALUE, not '{opt}'", file=sys.stderr)
            return EXIT_INPUT
        extra[key] = value
    files = api.emit(args.file, args.target, constants=constants_of(args), **extra)
    if args.stdout:
        for name, text in files.items():
            if len(files) > 1:
                print(f"==> {name} <==")
            sys.stdout.write(text)
        return EXIT_OK
    out = Path(args.output)
    try:
        for name, text in files.items():
            path = out / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    except OSError as exc:
        print(f"bt-compile emit: error: cannot write into {out}: {exc.strerror}", file=sys.stderr)
        return EXIT_INPUT
    return EXIT_OK
