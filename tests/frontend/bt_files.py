"""Helpers for the fixture and round-trip tests: where the `.bt` files are, what an `err/`
fixture expects, and a readable rendering of diagnostics for failure messages."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FIXTURES = ROOT / "tests" / "fixtures"
OK = sorted((FIXTURES / "ok").glob("*.bt"))
ERR = sorted((FIXTURES / "err").glob("*.bt"))

#: `# expect: E104 12:7` (or `-` for a diagnostic about the whole file, such as a binary file)
EXPECT = re.compile(rb"^# expect: ([EW]\d{3}) (?:(\d+):(\d+)|-)\s*$")


@dataclass(frozen=True)
class Expect:
    code: str
    line: int  # 0: no position (a file-level diagnostic)
    col: int


#: `# with: -D NAME=VALUE`: the fixture is checked with that compile-time constant value
WITH = re.compile(rb"^# with: -D (\w+)=(.+?)\s*$")


def expectations(path: Path) -> list[Expect]:
    """The `# expect:` lines at the top of an err fixture (read as bytes: some are not text)."""
    out = []
    for raw in path.read_bytes().split(b"\n"):
        m = EXPECT.match(raw)
        if not m:
            if WITH.match(raw):
                continue
            break
        out.append(Expect(m[1].decode(), int(m[2] or 0), int(m[3] or 0)))
    return out


def constants(path: Path) -> dict[str, str]:
    """The `# with: -D NAME=VALUE` lines among a fixture's header lines."""
    out = {}
    for raw in path.read_bytes().split(b"\n"):
        m = WITH.match(raw)
        if m:
            out[m[1].decode()] = m[2].decode()
        elif not EXPECT.match(raw):
            break
    return out


def valid_sources() -> list[Path]:
    """Every `.bt` file that must check cleanly: the examples and the ok fixtures."""
    return sorted(EXAMPLES.glob("*.bt")) + OK


def source_text(path: Path) -> str:
    return path.read_bytes().decode("utf-8", errors="replace")


def rendered(diags, path: Path) -> str:
    text = source_text(path)
    return "\n".join(d.render(text) for d in diags) or "(no diagnostics)"
