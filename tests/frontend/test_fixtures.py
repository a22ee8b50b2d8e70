"""Fixture files give exactly the diagnostics they declare.

`tests/fixtures/ok/*.bt` check with no diagnostic at all (no error, no warning);
`tests/fixtures/err/*.bt` start with `# expect: CODE LINE:COL` lines (and `# with: -D
NAME=VALUE` lines for a compile-time constant value) and give exactly those codes, the first diagnostic of each code at that position. Every code the front end can
produce has a fixture, and every fixture's code is documented in docs/diagnostics.md.
"""

from __future__ import annotations

import re

import pytest
from bt_files import ERR, OK, ROOT, constants, expectations, rendered

import bt_dsl


@pytest.mark.parametrize("path", OK, ids=lambda p: p.name)
def test_ok_fixture_checks_without_any_diagnostic(path):
    diags = bt_dsl.check(path)
    assert diags == [], f"{path.name} should be clean:\n{rendered(diags, path)}"
    mission = bt_dsl.load(path)
    assert mission.root is not None and mission.nodes


@pytest.mark.parametrize("path", ERR, ids=lambda p: p.name)
def test_err_fixture_gives_exactly_the_expected_codes_at_their_positions(path):
    expected = expectations(path)
    assert expected, f"{path.name} has no '# expect: CODE LINE:COL' line at its top"
    diags = bt_dsl.check(path, constants=constants(path))
    shown = rendered(diags, path)
    got_codes = {d.code for d in diags}
    want_codes = {e.code for e in expected}
    assert got_codes == want_codes, (
        f"{path.name}: expected codes {sorted(want_codes)}, got {sorted(got_codes)}:\n{shown}")
    for e in expected:
        first = next(d for d in diags if d.code == e.code)
        assert (first.span.line, first.span.col) == (e.line, e.col), (
            f"{path.name}: first {e.code} expected at {e.line}:{e.col}, "
            f"found at {first.span.line}:{first.span.col}:\n{shown}")
        assert first.message.strip(), f"{path.name}: {e.code} has an empty message"


@pytest.mark.parametrize("path", ERR, ids=lambda p: p.name)
def test_err_fixture_with_an_error_does_not_load(path):
    expected = expectations(path)
    if all(e.code.startswith("W") for e in expected):
        bt_dsl.load(path)  # warnings alone do not stop loading
        return
    with pytest.raises(bt_dsl.BtError) as info:
        bt_dsl.load(path, constants=constants(path))
    codes = {d.code for d in info.value.diagnostics}
    assert codes <= {e.code for e in expected}
    assert all(d.is_error for d in info.value.diagnostics)


def _codes_in_source() -> set[str]:
    codes = set()
    for folder in ("bt_dsl/frontend", "bt_dsl/passes"):
        for py in (ROOT / folder).glob("*.py"):
            codes |= set(re.findall(r'"([EW]\d{3})"', py.read_text(encoding="utf-8")))
    codes |= set(re.findall(r'"([EW]\d{3})"', (ROOT / "bt_dsl" / "api.py").read_text(encoding="utf-8")))
    return codes


def test_every_code_the_front_end_produces_has_an_err_fixture():
    covered = {e.code for p in ERR for e in expectations(p)}
    missing = _codes_in_source() - covered
    assert not missing, f"codes without a fixture in tests/fixtures/err: {sorted(missing)}"


def test_every_code_is_documented_in_diagnostics_md():
    doc = (ROOT / "docs" / "diagnostics.md").read_text(encoding="utf-8")
    documented = set(re.findall(r"^## ([EW]\d{3})\b", doc, flags=re.M))
    missing = (_codes_in_source() | {e.code for p in ERR for e in expectations(p)}) - documented
    assert not missing, f"codes missing from docs/diagnostics.md: {sorted(missing)}"


@pytest.mark.parametrize("path", [p for p in ERR if expectations(p)[0].line > 0], ids=lambda p: p.name)
def test_rendered_diagnostic_names_file_line_col_and_underlines_the_span(path):
    diags = bt_dsl.check(path, constants=constants(path))
    d = diags[0]
    text = d.render(path.read_bytes().decode("utf-8", errors="replace"))
    head, *rest = text.split("\n")
    sev = "error" if d.is_error else "warning"
    assert head == f"{path}:{d.span.line}:{d.span.col}: {sev}[{d.code}]: {d.message}", text
    if d.span.line and d.code != "E000":
        shown, caret = rest[0], rest[1]
        assert shown.lstrip().startswith(f"{d.span.line} | "), text
        source_line = path.read_bytes().decode("utf-8", errors="replace").split("\n")[d.span.line - 1]
        if d.span.col <= len(source_line):
            # the caret stands under the span's first character (long lines are shown clipped)
            assert shown[caret.index("^")] == source_line[d.span.col - 1], text
