"""Printing a mission back to `.bt` text loses nothing.

For every example and ok fixture: parse -> `format_mission` -> parse gives an equal model
(equality ignores spans and comments), formatting is idempotent, every comment of the
source is in the output, and the checked models (types, node paths) agree. A hypothesis
test then scatters comments over the files and asks the same.
"""

from __future__ import annotations

import difflib
import re

import pytest
from bt_files import valid_sources
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bt_dsl
from bt_dsl.frontend.builder import build
from bt_dsl.frontend.parser import parse
from bt_dsl.model.printer import format_mission

SOURCES = valid_sources()


def _diff(a: str, b: str, what: str) -> str:
    return "".join(difflib.unified_diff(a.splitlines(True), b.splitlines(True), what, f"{what} again"))


def _model_diff(m1, m2) -> str:
    """The first top-level field where two models differ, for a readable failure."""
    for name in ("name", "consts", "enums", "blackboard", "environment", "checks", "actions",
                 "subtrees", "tree", "specs"):
        a, b = getattr(m1, name), getattr(m2, name)
        if a != b:
            return f"field {name!r} differs:\n  before: {a!r}\n  after:  {b!r}"
    return "(models equal)"


def _assert_round_trip(text: str, label: str) -> str:
    first = build(text, label)
    printed = format_mission(first)
    second = build(printed, label)
    assert first == second, f"{label}: parse -> print -> parse changed the model\n" \
        f"{_model_diff(first, second)}\nprinted:\n{printed}"
    again = format_mission(second)
    assert again == printed, f"{label}: fmt is not idempotent\n{_diff(printed, again, label)}"
    _, comments = parse(text, label)
    lost = [c.text for c in comments if c.text not in printed]
    assert not lost, f"{label}: comments lost by fmt: {lost}\nprinted:\n{printed}"
    return printed


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_print_then_parse_gives_the_same_model_and_keeps_comments(path):
    _assert_round_trip(path.read_text(encoding="utf-8"), str(path))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_formatted_file_checks_to_the_same_instance_tree(path):
    text = path.read_text(encoding="utf-8")
    before = bt_dsl.load(text, str(path))
    after = bt_dsl.load(bt_dsl.format(text, str(path)), str(path))
    assert before == after
    assert [n.path for n in before.nodes] == [n.path for n in after.nodes]
    assert before.nodes == after.nodes


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_api_format_equals_printer_output(path):
    text = path.read_text(encoding="utf-8")
    assert bt_dsl.format(path) == format_mission(build(text, str(path)))


def _boundaries(text: str) -> list[int]:
    """Offsets between tokens (before a blank or a closing bracket), outside comments."""
    in_comment = [False] * (len(text) + 1)
    for m in re.finditer(r"#[^\n]*", text):
        for i in range(m.start(), m.end() + 1):
            in_comment[i] = True
    return [i for i, ch in enumerate(text) if ch in " \t\n,)}]" and not in_comment[i]]


@st.composite
def _commented(draw):
    """A valid source with comments put between tokens: at line ends, on lines of their own,
    and inside expressions, headers and blocks."""
    path = draw(st.sampled_from(SOURCES))
    text = path.read_text(encoding="utf-8")
    spots = draw(st.lists(st.sampled_from(_boundaries(text)), min_size=1, max_size=5, unique=True))
    for k, at in enumerate(sorted(spots, reverse=True)):
        own_line = draw(st.booleans())
        note = f"\n# note {k}\n" if own_line else f"  # note {k}\n"
        text = text[:at] + note + text[at:]
    return path.name, text


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_commented())
def test_comments_anywhere_survive_formatting(case):
    name, text = case
    _assert_round_trip(text, name)


@pytest.mark.parametrize("text", ["# only a comment\n", "# one\n\n# two\n", "mission m\n\n# after the header\n"])
def test_a_file_of_comments_only_keeps_them(text):
    out = bt_dsl.format(text)
    assert [ln for ln in text.splitlines() if ln.startswith("#")] == \
        [ln for ln in out.splitlines() if ln.startswith("#")], out
    assert bt_dsl.format(out) == out
