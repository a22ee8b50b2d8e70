"""`bt-compile run FILE`: run a mission in the reference interpreter and print its trace."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from bt_dsl import api
from bt_dsl.cli import EXIT_INPUT, EXIT_OK, add_constants_option, constants_of
from bt_dsl.errors import SemanticRuntimeError

LEGEND = ("S success, F failure, R running, . not ticked, ! halted in that tick, "
          "* value changed in that tick")
_LETTER = {"success": "S", "failure": "F", "running": "R", "invalid": "."}


def add_parser(sub):
    p = sub.add_parser(
        "run", help="run a mission in the reference interpreter",
        description="Run a mission tick by tick. Nondeterminism (environment values, leaf "
                    "choices, initial values) comes from a seeded random generator or from "
                    "an input trace (JSON lines, see docs/traces.md).")
    p.add_argument("file", metavar="FILE")
    add_constants_option(p)
    p.add_argument("--ticks", type=int, metavar="N",
                   help="number of ticks (default: 10, or the last tick of --inputs)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    src.add_argument("--inputs", metavar="TRACE", help="replay this input trace (JSON lines)")
    p.add_argument("--strict", action="store_true",
                   help="with --inputs: fail on choices the run does not use")
    p.add_argument("--save-inputs", metavar="FILE",
                   help="write the inputs the run used (an input trace that replays it)")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="text: a table per tick; json: output-trace JSON lines")
    return p


def run(args) -> int:
    if args.ticks is not None and args.ticks < 0:
        print("bt-compile run: error: --ticks must be >= 0", file=sys.stderr)
        return EXIT_INPUT
    mission = api.load(args.file, constants=constants_of(args))
    error = None
    try:
        trace = api.run(mission, args.ticks, seed=args.seed, inputs=args.inputs, strict=args.strict)
    except SemanticRuntimeError as exc:
        error = exc
        trace = getattr(exc, "trace", None)
    if trace is not None and trace.states:
        if args.format == "json":
            sys.stdout.write(trace.to_jsonl())
        else:
            source = f"inputs {args.inputs}" if args.inputs else f"seed {args.seed}"
            print(f"{args.file}: {len(trace.states) - 1} ticks ({source})")
            print(render_table(trace))
    if args.save_inputs and trace is not None:
        try:
            Path(args.save_inputs).write_text(trace.inputs_jsonl(), encoding="utf-8")
        except OSError as exc:
            print(f"bt-compile run: error: cannot write {args.save_inputs}: {exc.strerror}",
                  file=sys.stderr)
            return EXIT_INPUT
    if error is not None:
        print(f"bt-compile run: error: {error}", file=sys.stderr)
        return EXIT_INPUT
    return EXIT_OK


def _show(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


#: the marks only `bt-compile verify` puts in a counterexample table, explained when present
LEGEND_ATOMS = "spec: the formula's atoms, T true / F false in that tick (* changed)"
LEGEND_MARKED = "> in the margin: a variable or node the formula mentions"
LEGEND_LOOP = "^ in row loop: after the last tick the run goes back to this tick and repeats forever"
_ATOM_LABEL_MAX = 48


def _mark(label: str) -> str:
    # labels start with at least two spaces of indent: the mark takes the first, so a
    # marked row keeps its place in the tree and the label column keeps its width
    return ">" + label[1:]


def _short_paths(paths: list[str]) -> dict[str, str]:
    """Each leaf path by its shortest tail that no other of `paths` ends with (a local's
    row says `FinalSurface.commanded`, not the whole path, unless two leaves share a name)."""
    out = {}
    for p in paths:
        parts = p.split("/")
        for n in range(1, len(parts) + 1):
            tail = "/".join(parts[-n:])
            if not any(q != p and (q == tail or q.endswith("/" + tail)) for q in paths):
                break
        out[p] = tail
    return out


def render_table(trace, width: int | None = None, *, atoms=(), marked_vars=frozenset(),
                 marked_nodes=frozenset(), loop_start: int | None = None,
                 marked_legend: str = LEGEND_MARKED) -> str:
    """The trace as rows (variables, locals, nodes) by columns (ticks), in chunks that fit.

    For a counterexample (`bt-compile verify`): `atoms` = ((source text, value per tick),
    ...) gives a `spec` section first; rows of `marked_vars` (variable names, or
    `leaf/path.local`) and `marked_nodes` (node paths) get a `>` in the margin (the legend
    says why: `marked_legend`); `loop_start` adds a `loop` row with `^` under that tick.
    With none of them the table is as `bt-compile run` prints it.
    """
    obs = trace.observations()
    rows: list[tuple[str, list[str]]] = []
    if loop_start is not None:
        rows.append(("loop", ["^" if k == loop_start else "" for k in range(len(obs))]))
    if atoms:
        rows.append(("spec", [""] * len(obs)))
        for text, values in atoms:
            if len(text) > _ATOM_LABEL_MAX:
                text = text[: _ATOM_LABEL_MAX - 3] + "..."
            cells = [("T" if v else "F") + ("*" if k > 0 and v != values[k - 1] else "")
                     for k, v in enumerate(values)]
            rows.append((f"  {text}", cells))

    def var_rows(title: str, get, show=lambda name: name):
        names = list(get(obs[0]).keys())
        if not names:
            return
        rows.append((title, [""] * len(obs)))
        for name in names:
            cells, prev = [], None
            for k, o in enumerate(obs):
                v = get(o)[name]
                cells.append(_show(v) + ("*" if k > 0 and v != prev else ""))
                prev = v
            label = f"  {show(name)}"
            rows.append((_mark(label) if name in marked_vars else label, cells))

    var_rows("env", lambda o: o["env"])
    var_rows("blackboard", lambda o: o["blackboard"])
    leaves = _short_paths(list(obs[0]["locals"]))
    var_rows("locals", lambda o: {f"{leaf}.{n}": v for leaf, d in o["locals"].items() for n, v in d.items()},
             lambda key: f"{leaves[key.rsplit('.', 1)[0]]}.{key.rsplit('.', 1)[1]}")
    rows.append(("status", [""] * len(obs)))
    for path in obs[0]["status"]:
        depth = path.count("/")
        label = "  " * (depth + 1) + path.rsplit("/", 1)[-1]
        cells = [_LETTER[o["status"][path]] + ("!" if path in o["halted"] else "") for o in obs]
        rows.append((_mark(label) if path in marked_nodes else label, cells))
    label_w = max(len(r[0]) for r in rows)
    col_w = [max([len(str(k))] + [len(r[1][k]) for r in rows]) for k in range(len(obs))]
    width = width or shutil.get_terminal_size((100, 24)).columns
    out: list[str] = []
    start = 0
    while start < len(obs):
        end, used = start, label_w
        while end < len(obs) and (end == start or used + 2 + col_w[end] <= width):
            used += 2 + col_w[end]
            end += 1
        cols = range(start, end)
        out.append("tick".ljust(label_w) + "".join("  " + str(k).rjust(col_w[k]) for k in cols))
        for i, (label, cells) in enumerate(rows):
            if i == 0 and loop_start is not None and loop_start not in cols:
                continue  # the loop row only where its mark is
            out.append((label.ljust(label_w) + "".join("  " + cells[k].rjust(col_w[k]) for k in cols)).rstrip())
        out.append("")
        start = end
    out.append(LEGEND)
    extra = [text for text, shown in ((LEGEND_ATOMS, bool(atoms)),
                                      (marked_legend, bool(marked_vars or marked_nodes)),
                                      (LEGEND_LOOP, loop_start is not None)) if shown]
    out.extend(extra)
    return "\n".join(out)
