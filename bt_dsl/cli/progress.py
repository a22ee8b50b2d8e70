"""A progress line on a terminal, for work that takes more than a second.

`ProgressLine(stream)` is the callable library code is given as `progress(text)`: the
text says what is being done ("exploring: 120,000 states, depth 85", "paper_1_battery
(3/14)"). A background thread redraws one line of `stream` (stderr) with the latest text
and the time elapsed, a few times a second, once a second has passed (a quick check
prints nothing), and only when the stream is a terminal (logs and pipes stay clean), so
a single long step (one SAT query, one NuSMV run) still shows time passing. `close()`
stops the thread and erases the line, so the report that follows starts on a clean line.
"""

from __future__ import annotations

import shutil
import sys
import threading
import time

#: nothing is shown before this many seconds
DELAY_S = 1.0
#: seconds between redraws
PERIOD_S = 0.25


class ProgressLine:
    def __init__(self, prefix: str = "", stream=None, enabled: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.prefix = prefix
        if enabled is None:
            enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.enabled = enabled
        self.start = time.monotonic()
        self.text = ""
        self.shown = 0  # width of what is on the line now
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if enabled:
            self._thread = threading.Thread(target=self._run, name="progress-line", daemon=True)
            self._thread.start()

    def __call__(self, text: str) -> None:
        self.text = text

    def _run(self) -> None:
        if self._stop.wait(DELAY_S):
            return
        while not self._stop.is_set():
            self._draw()
            self._stop.wait(PERIOD_S)

    def _draw(self) -> None:
        if not self.text:
            return
        width = shutil.get_terminal_size((100, 24)).columns - 1
        line = f"{self.prefix}{self.text} ({time.monotonic() - self.start:.0f} s)"[:width]
        with self._lock:
            if self._stop.is_set():
                return
            self.stream.write("\r" + line.ljust(self.shown))
            self.stream.flush()
            self.shown = len(line)

    def close(self) -> None:
        if self._thread is None:
            return
        with self._lock:
            self._stop.set()
            if self.shown:
                self.stream.write("\r" + " " * self.shown + "\r")
                self.stream.flush()
                self.shown = 0
        self._thread.join()
        self._thread = None

    def __enter__(self) -> "ProgressLine":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
