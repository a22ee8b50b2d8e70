"""The examples in the language documentation are true.

docs/diagnostics.md: under each `## CODE` heading the first ```bt block (the bad example)
gives that code, and the second (the fix) loads without that code or any error.
docs/language.md: every ```bt block is a complete mission that loads without error.
"""

from __future__ import annotations

import re

import pytest
from bt_files import ROOT

import bt_dsl

DIAGNOSTICS = (ROOT / "docs" / "diagnostics.md").read_text(encoding="utf-8")
LANGUAGE = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
BLOCK = re.compile(r"^```bt\n(.*?)^```", re.S | re.M)


def _sections(doc: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    parts = re.split(r"^## ([EW]\d{3})\s*$", doc, flags=re.M)
    for code, body in zip(parts[1::2], parts[2::2]):
        body = re.split(r"^## ", body, flags=re.M)[0]
        out[code] = BLOCK.findall(body)
    return out


SECTIONS = _sections(DIAGNOSTICS)
WITH_EXAMPLES = sorted(c for c, blocks in SECTIONS.items() if blocks)


def _shown(diags, text):
    return "\n".join(d.render(text) for d in diags) or "(no diagnostics)"


def test_most_codes_have_a_bad_example_and_a_fix():
    without = sorted(c for c, blocks in SECTIONS.items() if len(blocks) != 2)
    # E000 (unreadable files) and E005 (deep nesting) cannot be shown as a short text;
    # E152 and E153 are about a -D option, not the file; E190 and E191 come from backends
    assert without == ["E000", "E005", "E152", "E153", "E190", "E191"], without


@pytest.mark.parametrize("code", WITH_EXAMPLES)
def test_bad_example_gives_its_code(code):
    bad = SECTIONS[code][0]
    diags = bt_dsl.check(bad)
    assert code in {d.code for d in diags}, f"the bad example for {code} gives:\n{_shown(diags, bad)}"


@pytest.mark.parametrize("code", WITH_EXAMPLES)
def test_fix_loads_without_the_code(code):
    fix = SECTIONS[code][1]
    diags = bt_dsl.check(fix)
    assert not any(d.code == code or d.is_error for d in diags), \
        f"the fix for {code} gives:\n{_shown(diags, fix)}"


LANGUAGE_BLOCKS = BLOCK.findall(LANGUAGE)


def test_language_reference_has_examples():
    assert len(LANGUAGE_BLOCKS) >= 10


@pytest.mark.parametrize("i", range(len(LANGUAGE_BLOCKS)))
def test_language_example_loads(i):
    text = LANGUAGE_BLOCKS[i]
    errors = [d for d in bt_dsl.check(text) if d.is_error]
    assert not errors, f"example {i} of docs/language.md:\n{text}\n{_shown(errors, text)}"


def test_only_the_api_page_holds_doctests():
    for page in ("language.md", "diagnostics.md", "cli.md"):
        assert ">>>" not in (ROOT / "docs" / page).read_text(encoding="utf-8"), page
