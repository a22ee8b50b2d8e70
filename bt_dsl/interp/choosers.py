"""Choosers: who resolves each nondeterministic point of a run.

A run meets three kinds of `ChoicePoint`:

- `INIT` (tick 0): the initial values; `options` is an `InitValuations`; answer a dict
  `{"<var>" | "<leaf path>.<local>": value}` (the input trace's `init` object);
- `ENV` (every tick): the sensed environment; `options` is an `EnvValuations`; answer a dict
  `{"<env var>": value}` listing every environment variable (the input trace's `env`);
- `LEAF`: a choice inside an action (`x := {..}`, `lo..hi`, `any`, `return a | b`); `node`
  is the leaf path, `label` the choice's label (`x`, `x.2`, `status`), `options` a tuple of
  model values (bool, int, enum member string, `Status`); answer one of them.

Values in dicts are JSON values (`true`, `3`, `"search"`); `step` checks every answer and
raises `ChoiceError` (naming tick, leaf, label) for one the model does not allow.

`RandomChooser(seed)`, `TraceChooser(lines)` (replays an input trace), `CallbackChooser(fn)`
(`fn(point) -> answer`). `successors` enumerates every answer itself.
"""

from __future__ import annotations

import enum
import json
import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Protocol

from bt_dsl.interp.faults import ChoiceError, InputTraceError
from bt_dsl.interp.layout import same_value, status_from_json
from bt_dsl.interp.valuations import show_options
from bt_dsl.model import Status


class PointKind(enum.Enum):
    INIT = "init"
    ENV = "env"
    LEAF = "leaf"


@dataclass(frozen=True)
class ChoicePoint:
    kind: PointKind
    tick: int
    node: str = ""
    label: str = ""
    options: Any = field(default=(), compare=False)


class Chooser(Protocol):
    def choose(self, point: ChoicePoint) -> Any: ...


class RandomChooser:
    """Seeded pseudo-random choices; the same seed gives the same run."""

    def __init__(self, seed: int | None = 0):
        self.seed = seed
        self.rng = random.Random(seed)

    def choose(self, point: ChoicePoint) -> Any:
        if point.kind is PointKind.LEAF:
            return self.rng.choice(point.options)
        return point.options.sample(self.rng)


class CallbackChooser:
    """Asks `fn(point)` at every point (a test's script, a user hook, an interactive prompt)."""

    def __init__(self, fn: Callable[[ChoicePoint], Any]):
        self.fn = fn

    def choose(self, point: ChoicePoint) -> Any:
        return self.fn(point)


@dataclass(frozen=True)
class InputLine:
    tick: int
    init: dict | None = None
    env: dict | None = None
    choices: dict = field(default_factory=dict)
    line: int = 0


def parse_input_lines(lines: Iterable[str | dict]) -> dict[int, InputLine]:
    """The lines of an input trace by tick; raises `InputTraceError` on a malformed line."""
    out: dict[int, InputLine] = {}
    for no, raw in enumerate(lines, 1):
        if isinstance(raw, str):
            if not raw.strip():
                continue
            try:
                obj = json.loads(raw)
            except json.JSONDecodeError as exc:
                raise InputTraceError(f"not JSON: {exc.msg} (column {exc.colno})", no) from None
        else:
            obj = raw
        if not isinstance(obj, dict):
            raise InputTraceError("each line must be a JSON object", no)
        tick = obj.get("tick")
        if not isinstance(tick, int) or isinstance(tick, bool) or tick < 0:
            raise InputTraceError("needs \"tick\": a number >= 0", no)
        allowed = {"tick", "init"} if tick == 0 else {"tick", "env", "choices"}
        extra = sorted(set(obj) - allowed)
        if extra:
            raise InputTraceError(f"unexpected key '{extra[0]}' for tick {tick} "
                                  f"(expected {', '.join(sorted(allowed))})", no)
        if tick in out:
            raise InputTraceError(f"tick {tick} appears twice (first on line {out[tick].line})", no)
        init, env, choices = obj.get("init"), obj.get("env"), obj.get("choices", {})
        if init is not None and not isinstance(init, dict):
            raise InputTraceError("\"init\" must be an object", no)
        if env is not None and not isinstance(env, dict):
            raise InputTraceError("\"env\" must be an object", no)
        if not isinstance(choices, dict) or not all(isinstance(v, dict) for v in choices.values()):
            raise InputTraceError("\"choices\" must map leaf paths to objects {label: value}", no)
        out[tick] = InputLine(tick, init, env, choices, no)
    return out


class TraceChooser:
    """Replays an input trace (JSON lines, see docs/traces.md).

    A missing line, value or choice, or one the model does not allow, is a `ChoiceError`
    naming the tick, leaf and label. Choices the run never asks for are ignored unless
    `strict`, in which case `step` reports them at the end of their tick.
    """

    def __init__(self, lines: Iterable[str | dict] | str, strict: bool = False):
        if isinstance(lines, str):
            lines = lines.splitlines()
        self.lines = parse_input_lines(lines)
        self.strict = strict
        self._used: set[tuple[int, str, str]] = set()

    @classmethod
    def from_file(cls, path: str | Path, strict: bool = False) -> "TraceChooser":
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise InputTraceError(f"cannot read {path}: {exc.strerror}") from None
        return cls(text.splitlines(), strict)

    @property
    def last_tick(self) -> int:
        return max((t for t in self.lines if t > 0), default=0)

    def choose(self, point: ChoicePoint) -> Any:
        if point.kind is PointKind.INIT:
            line = self.lines.get(0)
            return (line.init if line else None) or {}
        line = self.lines.get(point.tick)
        if line is None:
            raise ChoiceError(f"tick {point.tick}: the input trace has no line for this tick",
                              tick=point.tick)
        if point.kind is PointKind.ENV:
            return line.env if line.env is not None else ({} if not point.options.keys else None)
        given = line.choices.get(point.node, {})
        if point.label not in given:
            raise ChoiceError(f"tick {point.tick}: leaf '{point.node}' needs a choice for "
                              f"'{point.label}' (one of {show_options(point.options)}) but the "
                              f"input trace gives none", tick=point.tick, node=point.node,
                              label=point.label)
        self._used.add((point.tick, point.node, point.label))
        return match_option(point, given[point.label])

    def end_tick(self, tick: int) -> None:
        """In strict mode: complain about choices given for `tick` that the run did not use."""
        if not self.strict or tick not in self.lines:
            return
        for leaf, labels in self.lines[tick].choices.items():
            for label in labels:
                if (tick, leaf, label) not in self._used:
                    raise ChoiceError(f"tick {tick}: the input trace gives a choice for "
                                      f"'{leaf}' '{label}', which the run did not make",
                                      tick=tick, node=leaf, label=label)


def match_option(point: ChoicePoint, j: Any) -> Any:
    """The option of a LEAF point whose JSON form is `j`; `ChoiceError` if none is."""
    for o in point.options:
        if isinstance(o, Status):
            if status_from_json(j) is o:
                return o
        elif same_value(o, j):
            return o
    raise ChoiceError(f"tick {point.tick}: leaf '{point.node}': {json.dumps(j)} is not an allowed "
                      f"choice for '{point.label}' (allowed: {show_options(point.options)})",
                      tick=point.tick, node=point.node, label=point.label)


def check_leaf_answer(point: ChoicePoint, answer: Any) -> Any:
    """A chooser's answer at a LEAF point (a model value, or its JSON form such as
    `"success"`), checked to be one of the options; `ChoiceError` otherwise."""
    for o in point.options:
        if same_value(o, answer) or (isinstance(o, Status) and o is answer):
            return o
    return match_option(point, answer.value if isinstance(answer, Status) else answer)
