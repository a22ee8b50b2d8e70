"""`bt-compile`: the command-line front. The only place that prints or sets exit codes.

Each command is a module of this package with `add_parser(subparsers)` and `run(args) ->
int`; a command is a thin wrapper over a function of `bt_dsl.api`.

Exit codes: 0 all good; 1 an error in the input or a property violated; 2 unknown or
unsupported verdicts where proofs were asked for; 3 internal error.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from bt_dsl import __version__
from bt_dsl.errors import BtError, Diagnostic
from bt_dsl.model.printer import value_text

EXIT_OK, EXIT_INPUT, EXIT_UNKNOWN, EXIT_INTERNAL = 0, 1, 2, 3

#: command modules, in the order `--help` lists them
COMMANDS = ["check", "fmt", "run", "emit", "verify", "build", "simulate"]

EPILOG = """examples:
  bt-compile check examples/pipeline_inspection.bt
  bt-compile fmt --check examples/*.bt
  bt-compile fmt -i examples/pipeline_inspection.bt

exit codes: 0 ok, 1 input error or property violated, 2 unknown verdicts, 3 internal error
"""


class ArgumentParser(argparse.ArgumentParser):
    """argparse that exits with 1 (bad input) instead of 2, which means 'unknown verdict' here."""

    def error(self, message: str):  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def print_diagnostics(diags: list[Diagnostic], source: str | None, stream=None) -> None:
    stream = stream or sys.stderr
    for d in diags:
        print(d.render(source), file=stream)


def report_bt_error(exc: BtError) -> int:
    print_diagnostics(exc.diagnostics, exc.source)
    return EXIT_INPUT


def add_constants_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("-D", "--const", dest="constants", action="append", default=[], metavar="NAME=VALUE",
                   help="give the mission's constant NAME the value VALUE instead of the file's "
                        "(repeatable), e.g. -D LOSS_TICKS=20; generated code and reports name it")


def constants_of(args) -> dict[str, str]:
    """The `-D NAME=VALUE` options as {name: value} (BtError E153 for a malformed one)."""
    from bt_dsl.api import parse_constants

    return parse_constants(getattr(args, "constants", None) or [])


def constants_note(constants: dict) -> str | None:
    """One line naming the constants set at compile time (`Mission.overridden_json()`, or
    a report's `constants`), or None when there are none."""
    if not constants:
        return None
    given = ", ".join(f"{k} = {value_text(c['value'])} (file: {value_text(c['file'])})" for k, c in constants.items())
    return f"constants set: {given}"


def make_parser() -> ArgumentParser:
    parser = ArgumentParser(
        prog="bt-compile",
        description="Compile, check, verify and simulate behavior-tree missions written in .bt.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"bt-compile {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    for name in COMMANDS:
        module = importlib.import_module(f"bt_dsl.cli.{name}_cmd")
        p = module.add_parser(sub)
        p.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    try:
        return int(args.handler(args))
    except BtError as exc:
        return report_bt_error(exc)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except RecursionError:
        print("bt-compile: error: the input is nested too deeply to process", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - the one place that turns bugs into exit code 3
        if os.environ.get("BT_DSL_DEBUG"):
            traceback.print_exc()
        print(f"bt-compile: internal error: {type(exc).__name__}: {exc}\n"
              "  this is a bug in bt-compile; set BT_DSL_DEBUG=1 for the traceback and report it",
              file=sys.stderr)
        return EXIT_INTERNAL
