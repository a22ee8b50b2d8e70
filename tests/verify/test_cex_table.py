"""The counterexample table of `bt-compile verify` (text format): a `spec` section with the
formula's atoms (T/F per tick), `>` on the rows of what the formula mentions, a `loop` row
with `^` at the lasso's loop start; and `bt-compile run`'s table unchanged."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import bt_dsl
from bt_dsl import api
from bt_dsl.cli.run_cmd import _short_paths, render_table
from bt_dsl.cli.verify_cmd import render_report
from bt_dsl.verify.atoms import atom_text, atom_values, faulting_variable, mentions, spec_atoms
from bt_dsl.verify.result import VerifyReport

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SMALL = """
mission small

const TOP = 5

environment {
  go: bool
}

blackboard {
  x: int 0..TOP = 0
}

check Go = go

action Step writes x {
  if x < TOP {
    x := x + 1
  }
  return success
}

tree sequence(reactive) main {
  Go
  Step
}

invariant x_small: x < 3
ltl reaches_top: F (x == TOP and Step.success)
ltl mixed: G (go -> (if x >= 3 then Step.active else true)) or F x == TOP
ltl repeated: G (x < 3 or not x < 3) and F x < 3
"""

OVERFLOW = """
mission overflow
blackboard {
  y: int 0..2 = 0
}
action Bump writes y {
  y := y + 1
  return success
}
tree sequence(memory) main { Bump }
"""


@dataclasses.dataclass
class Table:
    """A parsed table: rows in order (chunks joined), each (label, cells over all ticks)."""

    ticks: list[int]
    rows: list[tuple[str, list[str]]]
    loop_marks: list[int]
    legend: list[str]

    def row(self, label: str) -> list[str]:
        found = [cells for lab, cells in self.rows if lab == label]
        assert len(found) == 1, f"{len(found)} rows labelled {label!r} in\n{self.labels()}"
        return found[0]

    def labels(self) -> list[str]:
        return [lab for lab, _ in self.rows]

    def marked(self) -> set[str]:
        return {lab[1:].strip() for lab, _ in self.rows if lab.startswith(">")}


def parse_table(text: str) -> Table:
    lines = text.splitlines()
    ticks: list[int] = []
    rows: list[tuple[str, list[str]]] = []
    loop_marks: list[int] = []
    i, legend_at = 0, None
    while i < len(lines):
        if not lines[i].startswith("tick"):
            legend_at = i
            break
        header = lines[i]
        cols = [int(x) for x in header.split()[1:]]
        # a column's cells are right-aligned under its tick number: where each number ends
        ends = []
        pos = 4
        for k in cols:
            pos = header.index(str(k), pos) + len(str(k))
            ends.append(pos)
        ticks += cols
        first = not rows
        j, n = i + 1, 0
        while lines[j]:
            line = lines[j]
            if line.startswith("loop"):
                loop_marks += [k for k, e in zip(cols, ends) if line[e - 1:e] == "^"]
            else:
                parts = line.rsplit(None, len(cols))
                label, cells = (parts[0], parts[1:]) if len(parts) == len(cols) + 1 else (line, [])
                if first:
                    rows.append((label, cells))
                else:
                    assert rows[n][0] == label, f"chunks disagree: {rows[n][0]!r} vs {label!r}"
                    rows[n][1].extend(cells)
                n += 1
            j += 1
        i = j + 1
    return Table(ticks, rows, loop_marks, lines[legend_at:] if legend_at is not None else [])


def _mission_and_report(source, *names):
    m = bt_dsl.load(source)
    return m, api.verify(m, only=list(names) if names else None)


def _table_of(report, m, name: str) -> tuple[Table, str]:
    """The parsed table of `name`'s counterexample in the text report, and the report."""
    text = render_report(report, "mission.bt", m)
    head = next(k for k, line in enumerate(text.splitlines()) if line.startswith(f"counterexample for {name} "))
    rest = text.splitlines()[head + 1:]
    start = next(k for k, line in enumerate(rest) if line.startswith("tick"))
    end = next((k for k, line in enumerate(rest) if line.startswith("counterexample for ")), len(rest))
    return parse_table("\n".join(rest[start:end]).rstrip("\n")), text


def _value(cell: str) -> str:
    return cell.rstrip("*!")


def _changes(cells: list[str]) -> list[bool]:
    return [c.endswith("*") for c in cells]


def _result(report, name):
    return next(r for r in report.results if r.name == name)


# ---- atoms ---------------------------------------------------------------------------

def test_atoms_are_the_maximal_boolean_leaves_under_connectives_and_temporal_operators():
    m = bt_dsl.load(SMALL)
    spec = {s.name: s for s in m.specs}
    assert [atom_text(a) for a in spec_atoms(spec["x_small"])] == ["x < 3"]
    assert [atom_text(a) for a in spec_atoms(spec["reaches_top"])] == ["x == TOP", "Step.success"]
    # the boolean if-then-else is a connective; the literal `true` reads nothing: no row
    assert [atom_text(a) for a in spec_atoms(spec["mixed"])] == ["go", "x >= 3", "Step.active", "x == TOP"]
    # repeats are listed once, at their first appearance
    assert [atom_text(a) for a in spec_atoms(spec["repeated"])] == ["x < 3"]


def test_mentions_are_the_variables_and_node_paths_of_the_formula():
    m = bt_dsl.load(SMALL)
    spec = {s.name: s for s in m.specs}
    got = mentions(spec["mixed"])
    assert got.variables == {"go", "x"} and got.nodes == {"main/Step"}
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    got = mentions(next(s for s in m.specs if s.name == "paper_1_battery"))
    assert got.variables == {"battery_low"}
    assert got.nodes == {"inspection/priorities/failsafe_trigger/failsafe/station_keeping"}


# ---- the table of an invariant and of lassos on a small mission -----------------------

def test_invariant_atom_row_is_the_formula_on_the_variable_row_and_false_at_the_end():
    m, report = _mission_and_report(SMALL, "x_small")
    table, text = _table_of(report, m, "x_small")
    xs = [int(_value(c)) for c in table.row("> x")]
    expected = ["T" if x < 3 else "F" for x in xs]
    got = table.row("  x < 3")
    assert [_value(c) for c in got] == expected, text
    assert _changes(got) == [k > 0 and expected[k] != expected[k - 1] for k in range(len(expected))], text
    assert _value(got[-1]) == "F", text
    assert table.labels()[0] == "spec" and table.labels().index("spec") < table.labels().index("env")
    assert table.marked() == {"x"}, text
    assert table.loop_marks == [] and not any(lab == "loop" for lab in table.labels())
    assert "  formula: x < 3" in text
    assert any(line.startswith("spec: ") for line in table.legend), text
    assert any(line.startswith("> ") for line in table.legend), text
    assert not any(line.startswith("^ ") for line in table.legend), text


def test_lasso_atoms_marks_and_loop_start():
    m, report = _mission_and_report(SMALL, "reaches_top")
    r = _result(report, "reaches_top")
    assert r.counterexample.loop_start is not None
    table, text = _table_of(report, m, "reaches_top")
    xs = [int(_value(c)) for c in table.row("> x")]
    step = [_value(c) for c in table.row(">   Step")]
    assert [_value(c) for c in table.row("  x == TOP")] == ["T" if x == 5 else "F" for x in xs], text
    assert [_value(c) for c in table.row("  Step.success")] == ["T" if s == "S" else "F" for s in step], text
    # F (x == TOP and Step.success) fails on the lasso: never both true
    both = [_value(a) == _value(b) == "T" for a, b in zip(table.row("  x == TOP"), table.row("  Step.success"))]
    assert not any(both), text
    assert table.marked() == {"x", "Step"}, text
    assert table.loop_marks == [r.counterexample.loop_start], text
    assert any(line.startswith("^ ") for line in table.legend), text


# ---- the bundled example -------------------------------------------------------------

@pytest.fixture(scope="module")
def pipeline():
    m = bt_dsl.load(EXAMPLES / "pipeline_inspection.bt")
    return m, api.verify(m, only=["paper_1_battery", "paper_2_rows"])


def test_pipeline_battery_atoms_follow_their_rows_and_show_the_violation(pipeline):
    m, report = pipeline
    table, text = _table_of(report, m, "paper_1_battery")
    low = [_value(c) for c in table.row("> battery_low")]
    keeping = [_value(c) for c in table.row(">         station_keeping")]
    assert [_value(c) for c in table.row("  battery_low")] == ["T" if v == "true" else "F" for v in low], text
    assert [_value(c) for c in table.row("  station_keeping.active")] == \
        ["F" if s == "." else "T" for s in keeping], text
    # G (battery_low -> station_keeping.active): some tick has T then F
    assert any((_value(a), _value(b)) == ("T", "F") for a, b in zip(
        table.row("  battery_low"), table.row("  station_keeping.active"))), text
    assert table.marked() == {"battery_low", "station_keeping"}, text
    assert table.loop_marks == [_result(report, "paper_1_battery").counterexample.loop_start], text


def test_pipeline_rows_lasso_marks_the_loop_start_and_every_mention(pipeline):
    m, report = pipeline
    cex = _result(report, "paper_2_rows").counterexample
    table, text = _table_of(report, m, "paper_2_rows")
    assert table.loop_marks == [cex.loop_start], text
    assert table.marked() == {"status", "RowsTask"}, text
    status = [_value(c) for c in table.row("> status")]
    assert [_value(c) for c in table.row("  status != m_station")] == \
        ["F" if s == "m_station" else "T" for s in status], text
    assert table.ticks == list(range(len(cex.ticks)))


def test_narrow_terminal_chunks_the_same_rows(pipeline, monkeypatch):
    m, report = pipeline
    monkeypatch.setenv("COLUMNS", "250")
    wide, _ = _table_of(report, m, "paper_1_battery")
    monkeypatch.setenv("COLUMNS", "60")
    narrow, text = _table_of(report, m, "paper_1_battery")
    assert narrow.rows == wide.rows and narrow.loop_marks == wide.loop_marks
    assert text.count("\ntick ") > 1, text


# ---- the replay fails: the plain table, no exception ----------------------------------

def test_tampered_inputs_give_the_table_without_the_spec_section():
    m, report = _mission_and_report(SMALL, "x_small")
    r = _result(report, "x_small")
    cex = r.counterexample
    assert atom_values(m, next(s for s in m.specs if s.name == "x_small"), cex) is not None
    flipped = [dict(line) for line in cex.inputs]
    last = next(line for line in reversed(flipped) if "env" in line)
    last["env"] = {"go": not last["env"]["go"]}  # replays, but to other states
    garbage = ({"tick": 1, "env": {"no_such_variable": 3}},)
    spec = next(s for s in m.specs if s.name == "x_small")
    for inputs in (tuple(flipped), garbage, ()):
        bad = dataclasses.replace(cex, inputs=inputs)
        assert atom_values(m, spec, bad) is None, inputs
        bad_report = VerifyReport(report.mission, report.engine,
                                  (dataclasses.replace(r, counterexample=bad),))
        table, text = _table_of(bad_report, m, "x_small")
        assert "spec" not in table.labels() and table.row("> x"), text
        assert not any(line.startswith("spec: ") for line in table.legend), text


def test_range_ok_marks_the_variable_that_overflows():
    m, report = _mission_and_report(OVERFLOW)
    r = _result(report, "range_ok")
    assert faulting_variable(m, r.counterexample) == "y"
    table, text = _table_of(report, m, "range_ok")
    assert table.marked() == {"y"} and "spec" not in table.labels(), text


# ---- bt-compile run: unchanged -------------------------------------------------------

# `render_table` of this run, as printed by the code before the spec section and marks
# existed (captured from it, not rebuilt)
RUN_BEFORE = """\
tick            0      1     2     3       4
env
  go        false  true*  true  true  false*
blackboard
  x             0     1*    2*    3*       3
status
  main          .      S     S     S       F
    Go          .      S     S     S       F
    Step        .      S     S     S       .

S success, F failure, R running, . not ticked, ! halted in that tick, * value changed in that tick"""


def test_run_table_is_unchanged():
    m = bt_dsl.load(SMALL)
    inputs = [{"tick": 0, "init": {"go": False}}]
    inputs += [{"tick": k, "env": {"go": k < 4}, "choices": {}} for k in range(1, 5)]
    trace = api.run(m, 4, inputs=inputs)
    got = render_table(trace, width=100)
    assert got == RUN_BEFORE, f"got:\n{got}\nexpected:\n{RUN_BEFORE}"


def test_locals_are_labelled_by_the_shortest_tail_no_other_leaf_has():
    paths = ["root/a/Go", "root/b/Go", "root/b/Stop", "root/Go"]
    short = _short_paths(paths)
    assert short == {"root/a/Go": "a/Go", "root/b/Go": "b/Go", "root/b/Stop": "Stop", "root/Go": "root/Go"}
    assert len(set(short.values())) == len(paths)
    # the pipeline: the two Surface instances are told apart by their own names
    table = render_table(api.run(EXAMPLES / "pipeline_inspection.bt", 2), width=250)
    rows = [ln.split()[0] for ln in table.split("locals\n", 1)[1].split("\nstatus", 1)[0].splitlines()]
    assert rows == ["FinalSurface.commanded", "EmergencySurface.commanded"], table
