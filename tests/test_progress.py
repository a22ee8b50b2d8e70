"""The progress line of long checks: shown on a terminal once a second has passed, never
in a pipe, erased before the report; and the checker tells it what it is doing."""

from __future__ import annotations

import io
import threading
from pathlib import Path

import bt_dsl
from bt_dsl import api
from bt_dsl.cli import progress as P

ROOT = Path(__file__).resolve().parents[1]


class Terminal(io.StringIO):
    def __init__(self) -> None:
        super().__init__()
        self.drawn = threading.Event()

    def isatty(self) -> bool:
        return True

    def write(self, s: str) -> int:
        self.drawn.set()
        return super().write(s)


def test_nothing_is_written_to_a_pipe(monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setattr(P, "DELAY_S", 0.0)
    pipe = io.StringIO()
    with P.ProgressLine("verify: ", pipe) as line:
        line("exploring")
    assert pipe.getvalue() == ""


def test_a_quick_job_prints_nothing_even_on_a_terminal() -> None:
    tty = Terminal()
    with P.ProgressLine("verify: ", tty) as line:  # the default delay is a second
        line("exploring")
    assert tty.getvalue() == ""


def test_a_long_job_shows_its_latest_text_and_erases_the_line(monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setattr(P, "DELAY_S", 0.0)
    monkeypatch.setattr(P, "PERIOD_S", 0.01)
    tty = Terminal()
    line = P.ProgressLine("verify: ", tty)
    line("exploring: 4,096 states, depth 12")
    assert tty.drawn.wait(10.0), "the progress thread never drew"
    line.close()
    out = tty.getvalue()
    assert out.startswith("\rverify: exploring: 4,096 states, depth 12 (")
    shown = out.split("\r")[-2]
    assert out.endswith("\r" + " " * len(shown) + "\r"), repr(out)
    line.close()  # twice is harmless


def test_the_checker_says_what_it_is_doing() -> None:
    heard: list[str] = []
    m = bt_dsl.load(ROOT / "examples" / "pipeline_inspection.bt")
    api.verify(m, progress=heard.append)
    assert any(t.startswith("exploring: ") and "states, depth" in t for t in heard), heard[:5]
    assert [t.split(" (")[0] for t in heard if not t.startswith("exploring")] == [s.name for s in m.specs]
    heard.clear()
    api.verify(m, engine="bmc", only=["one_task"], progress=heard.append)
    assert heard == ["one_task (1/1)"]
