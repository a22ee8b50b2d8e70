"""Compile-time constant values (`-D NAME=VALUE`, `load(..., constants=...)`, a binding's
`[constants]`): one `.bt` file verified at small bounds and flown at field values, with
every output naming the values it was made with, and every mistake a positioned error.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import bt_dsl
from bt_dsl import api
from bt_dsl.cli import main
from bt_dsl.errors import BtError
from bt_dsl.interp import RandomChooser, run
from bt_dsl.sim.binding import binding_constants, parse_binding

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = ROOT / "examples" / "pipeline_inspection.bt"
BINDING = ROOT / "examples" / "pipeline_inspection.sim.toml"

TIMER = """\
mission timer
const LIMIT = 2
const TWICE = LIMIT * 2
enum Mode { slow, fast }
const START = Mode.slow
blackboard {
  n: int 0..TWICE = 0
  mode: Mode = START
}
action Count writes n {
  if n < TWICE { n := n + 1 }
  return success
}
check Below = n < TWICE
tree sequence(reactive) root {
  Count
  Below
}
invariant bounded: n <= TWICE
"""


def codes(text: str, constants) -> list[tuple[str, int, str]]:
    with pytest.raises(BtError) as info:
        bt_dsl.load(text, constants=constants)
    return [(d.code, d.span.line, d.message) for d in info.value.diagnostics]


def test_a_constant_value_flows_into_dependent_constants_and_types() -> None:
    m = bt_dsl.load(TIMER, constants={"LIMIT": 5})
    assert m.const_values["LIMIT"] == 5 and m.const_values["TWICE"] == 10
    assert m.variables["n"].type.hi == 10
    assert [(c.name, c.value, c.file_value) for c in m.overridden_consts] == [("LIMIT", 5, 2)]
    # the interpreter counts to the new bound: n reaches 10 and stays there
    trace = run(m, 12, RandomChooser(0))
    assert [s.blackboard[0] for s in trace.states] == [*range(11), 10, 10]
    # without overrides nothing is marked
    assert bt_dsl.load(TIMER).overridden_consts == ()


def test_values_are_bt_expressions_of_any_kind() -> None:
    m = bt_dsl.load(TIMER, constants={"START": "Mode.fast", "LIMIT": "1 + 2"})
    assert m.const_values["START"] == "fast" and m.const_values["LIMIT"] == 3
    assert bt_dsl.load(TIMER, constants={"TWICE": "LIMIT + 1"}).const_values["TWICE"] == 3


def test_unknown_names_wrong_kinds_and_bad_values_are_errors_naming_the_option() -> None:
    assert codes(TIMER, {"LIMT": 3}) == [
        ("E152", 0, "-D LIMT=3: the mission has no constant 'LIMT'")]
    (d,) = codes(TIMER, {"LIMIT": "true"})
    assert d[:2] == ("E153", 2) and "-D LIMIT=true" in d[2] and "an int in the file" in d[2]
    (d,) = codes(TIMER, {"START": 3})
    assert d[:2] == ("E153", 5) and "a member of enum Mode" in d[2]
    (d,) = codes(TIMER, {"LIMIT": "2 +"})
    assert d[0] == "E153" and "not a constant expression" in d[2]
    (d,) = codes(TIMER, {"LIMIT": "n"})  # a variable is not a constant value
    assert d[:2] == ("E153", 2) and d[2].startswith("-D LIMIT=n:")
    # a later constant is not visible to an earlier one, as in the file
    (d,) = codes(TIMER, {"LIMIT": "TWICE"})
    assert d[0] == "E153"


def test_an_error_the_values_cause_in_the_file_says_which_values_were_set() -> None:
    with pytest.raises(BtError) as info:
        bt_dsl.load(TIMER, constants={"LIMIT": -1})
    (d,) = info.value.diagnostics
    assert d.code == "E107" and d.span.line == 7
    assert "this check used the values set with -D LIMIT=-1" in d.hint


def test_generated_files_name_the_values_they_were_made_with() -> None:
    m = bt_dsl.load(TIMER, constants={"LIMIT": 4})
    line = "Constants set at compile time (-D): LIMIT = 4 (file: 2)."
    for target in ("smv", "py_trees", "cpp"):
        files = api.emit(m, target)
        generated = {name: text for name, text in files.items()
                     if name.endswith((".smv", ".py", ".hpp", ".cpp")) and name != "bt_runtime.hpp"}  # shared runtime
        assert generated and all(line in text for text in generated.values()), (target, sorted(generated))
    assert line not in api.emit(bt_dsl.load(TIMER), "smv")["timer.smv"]


def test_the_api_refuses_constants_for_a_mission_loaded_without_them() -> None:
    m = bt_dsl.load(TIMER)
    with pytest.raises(ValueError, match="apply when a mission is loaded"):
        api.verify(m, constants={"LIMIT": 3})
    api.verify(m, constants={"LIMIT": 2})  # the values it has: fine


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_every_command_takes_minus_d(capsys, tmp_path) -> None:  # noqa: ANN001
    bt = tmp_path / "timer.bt"
    bt.write_text(TIMER, encoding="utf-8")
    code, out, _ = cli(capsys, "check", str(bt), "-D", "LIMIT=3")
    assert code == 0 and "constants set: LIMIT = 3 (file: 2)" in out
    code, out, _ = cli(capsys, "verify", str(bt), "-D", "LIMIT=3", "--format", "json")
    data = json.loads(out)
    assert code == 0 and data["constants"] == {"LIMIT": {"value": 3, "file": 2}}
    code, out, _ = cli(capsys, "run", str(bt), "-D", "LIMIT=3", "--ticks", "8", "--format", "json")
    assert code == 0 and [json.loads(x)["blackboard"]["n"] for x in out.splitlines()] == [0, 1, 2, 3, 4, 5, 6, 6, 6]
    code, out, _ = cli(capsys, "emit", "smv", str(bt), "-D", "LIMIT=3", "--stdout")
    assert code == 0 and "LIMIT = 3 (file: 2)" in out
    code, out, _ = cli(capsys, "build", str(bt), "-D", "LIMIT=3", "-o", str(tmp_path / "out"))
    assert code == 0 and "constants set: LIMIT = 3" in out
    assert json.loads((tmp_path / "out" / "verify.json").read_text())["constants"]["LIMIT"]["value"] == 3
    code, _, err = cli(capsys, "check", str(bt), "-D", "LIMIT")
    assert code == 1 and "E153" in err and "expected NAME=VALUE" in err and "Traceback" not in err
    code, _, err = cli(capsys, "verify", str(bt), "-D", "LIMT=3")
    assert code == 1 and "E152" in err and "did you mean 'LIMIT'?" in err


def test_a_binding_flies_its_constants_and_minus_d_wins(tmp_path) -> None:  # noqa: ANN001
    assert binding_constants(BINDING) == {"LOSS_TICKS": 20, "SEARCH_TICKS": 90, "MAX_REACQUISITIONS": 5}
    bound = api.bind(PIPELINE, BINDING)
    assert bound.mission.const_values["LOSS_TICKS"] == 20
    assert bound.binding.constants == (("LOSS_TICKS", 20), ("SEARCH_TICKS", 90), ("MAX_REACQUISITIONS", 5))
    bound = api.bind(PIPELINE, BINDING, constants={"LOSS_TICKS": 7})
    assert bound.mission.const_values["LOSS_TICKS"] == 7 and bound.mission.const_values["SEARCH_TICKS"] == 90
    # a mission loaded with other values cannot be flown with this binding
    with pytest.raises(BtError) as info:
        api.bind(bt_dsl.load(PIPELINE), BINDING)
    assert info.value.diagnostics[0].code == "S112"
    assert api.bind(bt_dsl.load(PIPELINE, constants=binding_constants(BINDING)), BINDING).mission.const_values[
        "SEARCH_TICKS"] == 90


def test_a_bindings_constants_are_checked_where_they_are_written() -> None:
    m = bt_dsl.load(PIPELINE)
    text = BINDING.read_text(encoding="utf-8").replace("LOSS_TICKS = 20 ", "LOSS_TICK = 20 ").replace(
        "SEARCH_TICKS = 90 ", "SEARCH_TICKS = true ")
    with pytest.raises(BtError) as info:
        parse_binding(text, m, "b.toml")
    got = [(d.code, d.message) for d in info.value.diagnostics]
    lines = text.split("\n")
    assert got == [("S112", "the mission has no constant 'LOSS_TICK'"),
                   ("S112", "'SEARCH_TICKS' is int in the mission, not bool")]
    spans = [d.span for d in info.value.diagnostics]
    assert lines[spans[0].line - 1].startswith("LOSS_TICK =") and lines[spans[1].line - 1].startswith("SEARCH_TICKS")


def test_simulate_names_the_flown_values_and_the_command_that_verifies_them(capsys) -> None:  # noqa: ANN001
    code, out, err = cli(capsys, "simulate", str(PIPELINE), "--duration", "30", "--no-baseline")
    assert code in (0, 1), err
    assert "constants set: LOSS_TICKS = 20 (file: 3), SEARCH_TICKS = 90 (file: 4), MAX_REACQUISITIONS = 5 (file: 2)" in out
    assert (f"verified by: bt-compile verify {PIPELINE} -D LOSS_TICKS=20 -D SEARCH_TICKS=90 "
            "-D MAX_REACQUISITIONS=5") in out
