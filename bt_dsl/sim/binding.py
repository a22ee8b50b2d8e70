"""The declarative binding of a mission to the simulator (a TOML file next to the `.bt`).

A binding says, without Python, how the abstract mission meets the simulated vehicle:

- ``[environment]``: each environment variable of the model from a simulator signal
  (``runner.SIGNALS``), directly or through a transform (threshold, hold, confirmation of
  detections, scaling to an integer, a map to enum members, a constant);
- ``[actions.<key>]`` (or ``[[actions.<key>]]`` for alternatives with ``when``): the
  manoeuvre an action commands while it runs (``goto``, ``rows``, ``tracking``,
  ``station_keeping``, ``surface``, ``idle``) with its parameters, the events it sends when
  it starts and ends (camera, sonar) and the points it records; ``<key>`` is a leaf path,
  an instance name or a definition name (the most specific wins);
- ``[hooks]``: the answers to the model's open choices (``return running | failure``),
  constant or decided by a signal;
- ``[initial]``: initial values the model leaves open (environment ones default to the
  signals at time 0);
- ``[monitor]``: specs declared violated in the model (still monitored, reported apart)
  and specs not to monitor; ``[run]``: the tick period and when a run is over.

:func:`load_binding` / :func:`parse_binding` check everything against the mission (every
environment variable bound, names of variables, actions, signals, specs, parameter names and
types, the values of hooks) and raise one :class:`bt_dsl.errors.BtError` with a positioned
diagnostic (codes ``S1xx``, docs/simulator.md) per problem. The result is plain frozen data;
:mod:`bt_dsl.sim.mission` runs it.
"""

from __future__ import annotations

import difflib
import enum
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bt_dsl.errors import BtError, Diagnostic, Span
from bt_dsl.model import Mission
from bt_dsl.model.expr import BinOp, Binary, BoolLit, EnumLit, Expr, IntLit, Unary, UnOp, VarRef
from bt_dsl.model.stmt import Assign, Return, choices_of
from bt_dsl.model.tree import Leaf, LeafKind
from bt_dsl.model.types import BoolType, EnumType, IntType, Status, Type

from .maneuvers import ZUnits

Point = tuple[float, float]


# ---------------------------------------------------------------- signals


class SignalType(enum.Enum):
    BOOL = "bool"
    FLOAT = "float"
    POINT = "point"
    POINTS = "points"
    TEXT = "text"


#: the type of every runner signal (``runner.SIGNALS`` says what each means)
SIGNAL_TYPES: dict[str, SignalType] = {
    "time": SignalType.FLOAT,
    "position": SignalType.POINT,
    "depth": SignalType.FLOAT,
    "altitude": SignalType.FLOAT,
    "heading_deg": SignalType.FLOAT,
    "speed": SignalType.FLOAT,
    "fuel": SignalType.FLOAT,
    "battery_low": SignalType.BOOL,
    "battery_critical": SignalType.BOOL,
    "pipe_detected": SignalType.BOOL,
    "detection": SignalType.POINT,
    "detections": SignalType.POINTS,
    "last_detection": SignalType.POINT,
    "detection_age": SignalType.FLOAT,
    "in_restricted_zone": SignalType.BOOL,
    "nav_done": SignalType.BOOL,
    "maneuver": SignalType.TEXT,
    "at_surface": SignalType.BOOL,
    "gps_fix": SignalType.BOOL,
    "camera_on": SignalType.BOOL,
}


class Compare(enum.Enum):
    BELOW = "below"
    ABOVE = "above"
    AT_MOST = "at_most"
    AT_LEAST = "at_least"

    def test(self, x: float, v: float) -> bool:
        if self is Compare.BELOW:
            return x < v
        if self is Compare.ABOVE:
            return x > v
        if self is Compare.AT_MOST:
            return x <= v
        return x >= v


class Rounding(enum.Enum):
    NEAREST = "nearest"
    FLOOR = "floor"
    CEIL = "ceil"


@dataclass(frozen=True)
class SignalSpec:
    """How one model value is read from the signals of a tick.

    Exactly one shape: a constant (``value``); a signal as is (``negate`` for ``"not x"``);
    a numeric signal against a threshold (``compare``/``threshold``); a boolean signal held
    true for ``hold`` seconds after it was last true; confirmed detections (``confirm``
    detections within ``radius`` m delivered in the last ``window`` s, this tick's among
    them); a numeric signal scaled to an integer (``scale``, ``offset``, ``rounding``,
    ``clamp`` to the variable's range); a text signal mapped to values (``mapping``,
    ``default``).
    """

    signal: str = ""
    negate: bool = False
    value: Any = None
    compare: Compare | None = None
    threshold: float = 0.0
    hold: float | None = None
    confirm: int | None = None
    window: float = 10.0
    radius: float = 30.0
    scale: float | None = None
    offset: float = 0.0
    rounding: Rounding = Rounding.NEAREST
    clamp: bool = True
    mapping: tuple[tuple[str, Any], ...] | None = None
    default: Any = None

    @property
    def is_constant(self) -> bool:
        return not self.signal


@dataclass(frozen=True)
class EnvBinding:
    variable: str
    source: SignalSpec


# ---------------------------------------------------------------- actions


class CommandKind(enum.Enum):
    GOTO = "goto"
    ROWS = "rows"
    TRACKING = "tracking"
    STATION_KEEPING = "station_keeping"
    SURFACE = "surface"
    IDLE = "idle"


class PointKind(enum.Enum):
    POSITION = "position"
    """The vehicle's (navigation) position when the action started."""
    DETECTION = "detection"
    """The newest detection when the action started (placed with the ping-time pose)."""
    LAST_RECORDED = "last_recorded"
    FIRST_RECORDED = "first_recorded"
    ROUTE_START = "route_start"
    ROUTE_END = "route_end"
    FIXED = "fixed"
    START = "start"
    """``"start:<action key>"``: the vehicle's position when (the latest started of) those
    bound actions last started, e.g. where a failsafe began."""


@dataclass(frozen=True)
class PointSource:
    kind: PointKind
    fixed: Point | None = None
    leaves: tuple[str, ...] = ()


@dataclass(frozen=True)
class Bearing:
    """A direction: the prior route's local bearing (``route``) or fixed degrees."""

    route: bool = True
    degrees: float = 0.0


class PathOrder(enum.Enum):
    RECORDED = "recorded"
    """In the order the points were recorded."""
    NEAREST_END = "nearest_end"
    """From the end nearest to the vehicle when the action started."""


@dataclass(frozen=True)
class PathSpec:
    """Goto over the recorded points, one after the other (medians of ``bin`` consecutive
    points), split into ``parts`` equal parts of which part ``part`` is run (both
    blackboard variables, or the whole path)."""

    part: str | None = None
    parts: str | None = None
    bin: int = 1
    order: PathOrder = PathOrder.NEAREST_END


class DoneKind(enum.Enum):
    MANOEUVRE = "manoeuvre"
    """``nav_done`` is the simulator's: the manoeuvre finished."""
    ROUTE_END = "route_end"
    """``nav_done`` once the vehicle is past the prior route's end (by ``done_margin``)."""
    NEVER = "never"


class EventName(enum.Enum):
    CAMERA_ON = "camera_on"
    CAMERA_OFF = "camera_off"
    SONAR_ON = "sonar_on"
    SONAR_OFF = "sonar_off"
    RECORD_POINT = "record_point"


@dataclass(frozen=True)
class EventSpec:
    name: EventName | None = None
    message: str = ""


@dataclass(frozen=True)
class RecordSpec:
    """RECORD_POINT for each detection delivered while the action runs; a detection farther
    than ``gate`` m from the previous recorded point is skipped (a false positive lands
    anywhere in the swath) unless nothing was recorded for ``gate_timeout`` s."""

    gate: float | None = None
    gate_timeout: float = 20.0


@dataclass(frozen=True)
class CommandSpec:
    """One alternative of an action's binding: the manoeuvre (or none) and its events."""

    kind: CommandKind | None
    when: Expr | None = None
    when_text: str = ""
    speed: float | None = None
    """None: the vehicle's cruise speed (0 for surface and idle)."""
    z: float | None = None
    """None: the sonar's recommended altitude (the surface for station keeping)."""
    z_units: ZUnits = ZUnits.ALTITUDE
    target: tuple[PointSource, ...] = ()
    offset_right: float = 0.0
    tolerance: float | None = None
    path: PathSpec | None = None
    origin: tuple[PointSource, ...] = (PointSource(PointKind.POSITION),)
    bearing: Bearing = Bearing()
    back: float = 0.0
    left: float = 0.0
    width: float = 0.0
    length: float = 0.0
    hstep: float | None = None
    curve_right: bool = True
    offset: float = 15.0
    bearing_hint: Bearing | None = Bearing()
    center: tuple[PointSource, ...] = (PointSource(PointKind.POSITION),)
    radius: float = 10.0
    duration: float = 0.0
    done: DoneKind = DoneKind.MANOEUVRE
    done_margin: float = 20.0
    on_start: tuple[EventSpec, ...] = ()
    on_end: tuple[EventSpec, ...] = ()
    record: RecordSpec | None = None


@dataclass(frozen=True)
class ActionBinding:
    path: str
    """The leaf bound."""
    key: str
    """The key it was bound by (path, instance name or definition)."""
    variants: tuple[CommandSpec, ...]


@dataclass(frozen=True)
class HookBinding:
    """The answer to open choice ``label`` of the leaves ``paths``: the first value of the
    preference list that the model allows at that point."""

    key: str
    paths: tuple[str, ...]
    label: str
    when: SignalSpec | None
    then: tuple[Any, ...]
    orelse: tuple[Any, ...] = ()


@dataclass(frozen=True)
class Binding:
    source: str
    mission: str
    environment: tuple[EnvBinding, ...]
    actions: tuple[ActionBinding, ...] = ()
    hooks: tuple[HookBinding, ...] = ()
    initial: tuple[tuple[str, Any], ...] = ()
    expect_violated: tuple[str, ...] = ()
    skip: tuple[str, ...] = ()
    tick_period: float | None = None
    finish_actions: tuple[str, ...] = ()
    finish_after: float = 60.0
    finish_on_root: bool = False
    """End the run when the root returns success or failure."""
    constants: tuple[tuple[str, Any], ...] = ()
    """``[constants]``: values the mission is flown with (``-D`` of the other commands)."""
    text: str = field(default="", compare=False, repr=False)

    def action(self, path: str) -> ActionBinding | None:
        return next((a for a in self.actions if a.path == path), None)


# ---------------------------------------------------------------- TOML positions


_KEY = r'(?:"(?:[^"\\]|\\.)*"|\'[^\']*\'|[A-Za-z0-9_-]+)'
_DOTTED = rf"{_KEY}(?:\s*\.\s*{_KEY})*"
_TABLE = re.compile(rf"^\s*\[\s*({_DOTTED})\s*\]")
_ARRAY_TABLE = re.compile(rf"^\s*\[\[\s*({_DOTTED})\s*\]\]")
_ASSIGN = re.compile(rf"^(\s*)({_DOTTED})\s*=\s*")
_INLINE = re.compile(rf"({_KEY})\s*=\s*")


def _key_parts(dotted: str) -> tuple[str, ...]:
    parts = re.findall(_KEY, dotted)
    return tuple(p[1:-1] if p[:1] in "\"'" else p for p in parts)


def _value_end(line: str, start: int) -> int:
    """End column (exclusive, 0-based) of a value starting at ``start``: before a comment."""
    quote = None
    i = start
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\" and quote == '"':
                i += 1
            elif ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            break
        i += 1
    return len(line[:i].rstrip())


class Locator:
    """Where each key (and its value) of a TOML text is: table paths as ``tomllib`` nests
    them, an array of tables indexed (``("actions", "RowsTask", 0, "when")``)."""

    def __init__(self, text: str, file: str) -> None:
        self.file = file
        self.keys: dict[tuple, Span] = {}
        self.values: dict[tuple, Span] = {}
        current: tuple = ()
        counts: dict[tuple, int] = {}
        for no, line in enumerate(text.split("\n"), 1):
            m = _ARRAY_TABLE.match(line) or _TABLE.match(line)
            if m:
                path = self._header(m, no)
                if m.re is _ARRAY_TABLE:
                    idx = counts.get(path, 0)
                    counts[path] = idx + 1
                    current = (*path, idx)
                    self.keys.setdefault(current, self.keys[path])
                else:
                    current = path
                continue
            m = _ASSIGN.match(line)
            if not m:
                continue
            path = (*current, *_key_parts(m.group(2)))
            self.keys[path] = Span(no, m.start(2) + 1, no, m.end(2) + 1, file)
            vstart = m.end()
            vend = _value_end(line, vstart)
            self.values[path] = Span(no, vstart + 1, no, max(vend, vstart + 1) + 1, file)
            if line[vstart:vstart + 1] == "{":
                for im in _INLINE.finditer(line, vstart + 1, vend):
                    sub = (*path, *_key_parts(im.group(1)))
                    self.keys[sub] = Span(no, im.start(1) + 1, no, im.end(1) + 1, file)
                    v0 = im.end()
                    v1 = v0
                    depth = 0
                    quote = None
                    while v1 < vend:
                        ch = line[v1]
                        if quote:
                            if ch == quote:
                                quote = None
                        elif ch in "\"'":
                            quote = ch
                        elif ch in "[{":
                            depth += 1
                        elif ch in "]}":
                            if depth == 0:
                                break
                            depth -= 1
                        elif ch == "," and depth == 0:
                            break
                        v1 += 1
                    end = len(line[:v1].rstrip())
                    self.values[sub] = Span(no, v0 + 1, no, max(end, v0 + 1) + 1, file)

    def _header(self, m: re.Match, no: int) -> tuple:
        """A table header's path; each prefix points at its own (last) component."""
        parts = []
        for km in re.finditer(_KEY, m.group(1)):
            k = km.group(0)
            parts.append(k[1:-1] if k[:1] in "\"'" else k)
            start = m.start(1) + km.start()
            self.keys.setdefault(tuple(parts), Span(no, start + 1, no, start + len(k) + 1, self.file))
        return tuple(parts)

    def key(self, path: tuple) -> Span:
        for k in range(len(path), 0, -1):
            span = self.keys.get(tuple(path[:k]))
            if span is not None:
                return span
        return Span(file=self.file)

    def value(self, path: tuple) -> Span:
        span = self.values.get(tuple(path))
        return span if span is not None else self.key(path)


# ---------------------------------------------------------------- parsing


def _did_you_mean(word: str, options) -> str:
    close = difflib.get_close_matches(word, sorted(set(options)), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


_TOP_KEYS = ("mission", "constants", "run", "environment", "actions", "hooks", "initial", "monitor")
_RUN_KEYS = ("tick_period", "finish", "finish_after", "finish_on_root")
_MONITOR_KEYS = ("expect_violated", "skip")
_SOURCE_KEYS = ("signal", "value", "below", "above", "at_most", "at_least", "hold", "confirm",
                "window", "radius", "scale", "offset", "round", "clamp", "map", "default")
_COMMON_KEYS = ("command", "when", "speed", "depth", "altitude", "on_start", "on_end", "record",
                "record_gate", "record_gate_timeout", "done", "done_margin")
_KIND_KEYS: dict[CommandKind | None, tuple[str, ...]] = {
    CommandKind.GOTO: ("target", "offset_right", "tolerance", "through", "part", "parts", "bin", "order"),
    CommandKind.ROWS: ("origin", "bearing", "back", "left", "width", "length", "hstep", "curve_right"),
    CommandKind.TRACKING: ("offset", "bearing_hint"),
    CommandKind.STATION_KEEPING: ("center", "radius", "duration"),
    CommandKind.SURFACE: (),
    CommandKind.IDLE: (),
    None: (),
}

#: how specific a key of ``[actions]`` is: a path beats an instance name beats a definition
_PATH, _NAME, _DEFINITION = 3, 2, 1


class _Parser:
    def __init__(self, mission: Mission, text: str, file: str) -> None:
        self.m = mission
        self.text = text
        self.file = file
        self.loc = Locator(text, file)
        self.diags: list[Diagnostic] = []
        self.action_leaves = [n for n in mission.nodes if isinstance(n, Leaf) and n.kind is LeafKind.ACTION]
        self.check_leaves = [n for n in mission.nodes if isinstance(n, Leaf) and n.kind is LeafKind.CHECK]

    # -- diagnostics --
    def err(self, code: str, message: str, path: tuple, hint: str = "", value: bool = False) -> None:
        span = self.loc.value(path) if value else self.loc.key(path)
        self.diags.append(Diagnostic(code, message, span, hint))

    def table(self, data: Any, path: tuple, what: str) -> dict | None:
        if not isinstance(data, dict):
            self.err("S107", f"{what} must be a table", path, value=True)
            return None
        return data

    def unknown_keys(self, data: Mapping, allowed, path: tuple, what: str) -> None:
        for k in data:
            if k not in allowed:
                hint = _did_you_mean(k, allowed) or f"known keys: {', '.join(allowed)}"
                self.err("S101", f"unknown key '{k}' in {what}", (*path, k), hint)

    def number(self, data: Mapping, key: str, path: tuple, default: Any, positive: bool = False,
               integer: bool = False) -> Any:
        if key not in data:
            return default
        v = data[key]
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok or (isinstance(v, float) and not math.isfinite(v)):
            self.err("S107", f"'{key}' must be {'an integer' if integer else 'a number'}, not {v!r}",
                     (*path, key), value=True)
            return default
        if positive and v <= 0:
            self.err("S107", f"'{key}' must be positive, not {v!r}", (*path, key), value=True)
            return default
        return int(v) if integer else float(v)

    def flag(self, data: Mapping, key: str, path: tuple, default: bool) -> bool:
        if key not in data:
            return default
        v = data[key]
        if not isinstance(v, bool):
            self.err("S107", f"'{key}' must be true or false, not {v!r}", (*path, key), value=True)
            return default
        return v

    def names(self, data: Mapping, key: str, path: tuple) -> list[str]:
        v = data.get(key, [])
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.err("S107", f"'{key}' must be a name or a list of names", (*path, key), value=True)
            return []
        return v

    # -- the file --
    def parse(self, data: dict) -> Binding:
        self.unknown_keys(data, _TOP_KEYS, (), "the binding")
        name = data.get("mission")
        if name is not None and name != self.m.name:
            self.err("S111", f"this binding is for mission '{name}', not '{self.m.name}'",
                     ("mission",), value=True)
        constants = self.constants(data.get("constants", {}))
        run = self.table(data.get("run", {}), ("run",), "[run]") or {}
        self.unknown_keys(run, _RUN_KEYS, ("run",), "[run]")
        tick = self.number(run, "tick_period", ("run",), None, positive=True)
        finish = tuple(p for k in self.names(run, "finish", ("run",))
                       for p in self.leaves_for(k, ("run", "finish"), actions_only=True))
        finish_after = self.number(run, "finish_after", ("run",), 60.0)
        finish_on_root = self.flag(run, "finish_on_root", ("run",), False)
        env = self.environment(data.get("environment", {}))
        actions = self.actions(data.get("actions", {}))
        hooks = self.hooks(data.get("hooks", {}))
        initial = self.initial(data.get("initial", {}))
        mon = self.table(data.get("monitor", {}), ("monitor",), "[monitor]") or {}
        self.unknown_keys(mon, _MONITOR_KEYS, ("monitor",), "[monitor]")
        specs = [s.name for s in self.m.specs]
        listed = {}
        for key in _MONITOR_KEYS:
            listed[key] = self.names(mon, key, ("monitor",))
            for s in listed[key]:
                if s not in specs:
                    self.err("S109", f"no spec named '{s}'", ("monitor", key),
                             _did_you_mean(s, specs), value=True)
        return Binding(
            source=self.file,
            mission=self.m.name,
            environment=env,
            actions=actions,
            hooks=hooks,
            initial=initial,
            expect_violated=tuple(listed["expect_violated"]),
            skip=tuple(listed["skip"]),
            tick_period=tick,
            finish_actions=finish,
            finish_after=finish_after,
            finish_on_root=finish_on_root,
            constants=constants,
            text=self.text,
        )

    # -- [environment] --
    def environment(self, data: Any) -> tuple[EnvBinding, ...]:
        table = self.table(data, ("environment",), "[environment]")
        if table is None:
            return ()
        known = {v.name: v for v in self.m.environment.vars}
        out = []
        for name, spec in table.items():
            path = ("environment", name)
            var = known.get(name)
            if var is None:
                hint = _did_you_mean(name, known) or (
                    f"environment variables: {', '.join(known)}" if known else "the mission senses nothing")
                self.err("S102", f"the mission has no environment variable '{name}'", path, hint)
                continue
            src = self.source(spec, path, var.type, f"environment variable '{name}'")
            if src is not None:
                out.append(EnvBinding(name, src))
        missing = [n for n in known if n not in table]
        for n in missing:
            var = known[n]
            self.diags.append(Diagnostic(
                "S103", f"environment variable '{n}' ({var.type}) is not bound to a signal",
                self.loc.key(("environment",)),
                f"add `{n} = \"<signal>\"` to [environment]; signals: {', '.join(SIGNAL_TYPES)}"))
        return tuple(out)

    def source(self, spec: Any, path: tuple, target: Type, what: str) -> SignalSpec | None:
        """A :class:`SignalSpec` for a value of type ``target``."""
        if isinstance(spec, str):
            negate = False
            name = spec.strip()
            if name.startswith("not "):
                negate, name = True, name[4:].strip()
            return self._signal_spec(SignalSpec(signal=name, negate=negate), path, target, what, value=True)
        if isinstance(spec, dict):
            self.unknown_keys(spec, _SOURCE_KEYS, path, what)
            if "value" in spec:
                if len(spec) > 1:
                    self.err("S105", "a constant ('value') takes no other keys", path)
                v = self.constant(spec["value"], target, (*path, "value"))
                return None if v is _BAD else SignalSpec(value=v)
            sig = spec.get("signal")
            if not isinstance(sig, str):
                self.err("S105", f"{what}: give 'signal' (one of the simulator's signals) or 'value'", path)
                return None
            kw: dict[str, Any] = {"signal": sig}
            shapes = []
            for c in Compare:
                if c.value in spec:
                    shapes.append(c.value)
                    kw["compare"] = c
                    kw["threshold"] = self.number(spec, c.value, path, 0.0)
            if "hold" in spec:
                shapes.append("hold")
                kw["hold"] = self.number(spec, "hold", path, 0.0)
            if "confirm" in spec:
                shapes.append("confirm")
                kw["confirm"] = self.number(spec, "confirm", path, 1, positive=True, integer=True)
                kw["window"] = self.number(spec, "window", path, 10.0, positive=True)
                kw["radius"] = self.number(spec, "radius", path, 30.0, positive=True)
            if "scale" in spec or "offset" in spec or "round" in spec:
                shapes.append("scale")
                kw["scale"] = self.number(spec, "scale", path, 1.0)
                kw["offset"] = self.number(spec, "offset", path, 0.0)
                r = spec.get("round", "nearest")
                try:
                    kw["rounding"] = Rounding(r)
                except ValueError:
                    self.err("S105", f"'round' is one of {', '.join(x.value for x in Rounding)}, not {r!r}",
                             (*path, "round"), value=True)
                kw["clamp"] = self.flag(spec, "clamp", path, True)
            if "map" in spec:
                shapes.append("map")
                mp = spec["map"]
                if not isinstance(mp, dict):
                    self.err("S105", "'map' must be a table from signal values to values", (*path, "map"), value=True)
                else:
                    items = []
                    for k, v in mp.items():
                        cv = self.constant(v, target, (*path, "map", k))
                        if cv is not _BAD:
                            items.append((k, cv))
                    kw["mapping"] = tuple(items)
                if "default" in spec:
                    d = self.constant(spec["default"], target, (*path, "default"))
                    kw["default"] = None if d is _BAD else d
                else:
                    self.err("S105", "'map' needs a 'default' for the values it does not list",
                             (*path, "map"))
            if len(shapes) > 1:
                self.err("S105", f"{what}: one transform at a time, not {' and '.join(shapes)}", path)
                return None
            for key in ("window", "radius"):
                if key in spec and "confirm" not in spec:
                    self.err("S105", f"'{key}' belongs to 'confirm'", (*path, key))
            if "default" in spec and "map" not in spec:
                self.err("S105", "'default' belongs to 'map'", (*path, "default"))
            if "clamp" in spec and kw.get("scale") is None:
                self.err("S105", "'clamp' belongs to 'scale'", (*path, "clamp"))
            return self._signal_spec(SignalSpec(**kw), path, target, what)
        self.err("S105", f"{what}: expected a signal name or a table, not {spec!r}", path, value=True)
        return None

    def _signal_spec(self, s: SignalSpec, path: tuple, target: Type, what: str,
                     value: bool = False) -> SignalSpec | None:
        sig_path = path if value else (*path, "signal")
        st = SIGNAL_TYPES.get(s.signal)
        if st is None:
            self.err("S104", f"no simulator signal '{s.signal}'", sig_path,
                     _did_you_mean(s.signal, SIGNAL_TYPES) or f"signals: {', '.join(SIGNAL_TYPES)}",
                     value=True)
            return None
        problem = None
        if isinstance(target, BoolType):
            if s.compare is not None:
                if st is not SignalType.FLOAT:
                    problem = f"a threshold needs a numeric signal; '{s.signal}' is {st.value}"
            elif s.confirm is not None:
                if st is not SignalType.POINTS:
                    problem = "'confirm' counts detections: use signal \"detections\""
            elif s.hold is not None:
                if st not in (SignalType.BOOL, SignalType.POINT, SignalType.POINTS):
                    problem = f"'hold' needs a boolean signal; '{s.signal}' is {st.value}"
            elif s.mapping is not None:
                if st is not SignalType.TEXT:
                    problem = f"'map' needs a text signal; '{s.signal}' is {st.value}"
            elif s.scale is not None:
                problem = "a boolean is not scaled; use a threshold (below, above, at_most, at_least)"
            elif st is SignalType.FLOAT:
                problem = (f"'{s.signal}' is a number: give a threshold, e.g. "
                           f"{{ signal = \"{s.signal}\", below = ... }}")
            elif st is SignalType.TEXT:
                problem = f"'{s.signal}' is text: give a 'map' to true/false"
        elif isinstance(target, IntType):
            if s.mapping is not None:
                if st is not SignalType.TEXT:
                    problem = f"'map' needs a text signal; '{s.signal}' is {st.value}"
            elif st is not SignalType.FLOAT:
                problem = f"an integer ({target}) needs a numeric signal; '{s.signal}' is {st.value}"
            elif s.compare is not None or s.hold is not None or s.confirm is not None or s.negate:
                problem = f"an integer ({target}) takes 'scale', 'offset' and 'round', not a test"
        elif isinstance(target, EnumType):
            if st is not SignalType.TEXT or s.mapping is None:
                problem = (f"an enum ({target.name}) needs a text signal with a 'map' to its "
                           f"members ({', '.join(target.members)})")
        if s.negate and not isinstance(target, BoolType):
            problem = "'not' applies to booleans only"
        if problem:
            self.err("S105", f"{what}: {problem}", path, value=value)
            return None
        return s

    def constant(self, v: Any, target: Type, path: tuple) -> Any:
        ok = False
        if isinstance(target, BoolType):
            ok = isinstance(v, bool)
        elif isinstance(target, IntType):
            ok = isinstance(v, int) and not isinstance(v, bool) and target.lo <= v <= target.hi
        elif isinstance(target, EnumType):
            ok = isinstance(v, str) and v in target.members
        elif target is _STATUS:
            ok = isinstance(v, str) and v in ("success", "failure", "running")
            if ok:
                return Status(v)
        if not ok:
            self.err("S107", f"{v!r} is not a value of type {_type_text(target)}", path, value=True)
            return _BAD
        return v

    # -- [actions] --
    def leaves_for(self, key: str, path: tuple, actions_only: bool = True) -> list[str]:
        return [p for p, _ in self._resolve(key, path, actions_only)]

    def _resolve(self, key: str, path: tuple, actions_only: bool) -> list[tuple[str, int]]:
        if key in self.m.node_by_path:
            node = self.m.node_by_path[key]
            if isinstance(node, Leaf) and node.kind is LeafKind.ACTION:
                return [(key, _PATH)]
        named = [n.path for n in self.action_leaves if n.name == key]
        if named:
            return [(p, _NAME) for p in named]
        defined = [n.path for n in self.action_leaves if n.definition == key]
        if defined:
            return [(p, _DEFINITION) for p in defined]
        if key in self.m.node_by_path or any(n.name == key or n.definition == key for n in self.check_leaves):
            self.err("S106", f"'{key}' is not an action leaf (checks and composites command nothing)",
                     path, value=path[-1] != key)
            return []
        options = [n.name for n in self.action_leaves] + [n.definition for n in self.action_leaves]
        self.err("S106", f"no action leaf, instance name or definition '{key}'", path,
                 _did_you_mean(key, options) or f"actions: {', '.join(sorted(set(options)))}",
                 value=path[-1] != key)
        return []

    def actions(self, data: Any) -> tuple[ActionBinding, ...]:
        table = self.table(data, ("actions",), "[actions]")
        if table is None:
            return ()
        chosen: dict[str, tuple[int, str, tuple[CommandSpec, ...]]] = {}
        for key, spec in table.items():
            path = ("actions", key)
            leaves = self._resolve(key, path, True)
            if isinstance(spec, dict):
                variants = [self.command(spec, path, key)]
            elif isinstance(spec, list) and all(isinstance(x, dict) for x in spec):
                variants = [self.command(x, (*path, i), key) for i, x in enumerate(spec)]
                for v in variants[:-1]:
                    if v is not None and v.when is None:
                        self.err("S107", f"only the last alternative of '{key}' may lack 'when' "
                                 "(the first whose 'when' holds is used)", path)
                        break
            else:
                self.err("S107", f"actions.{key} must be a table or an array of tables", path, value=True)
                continue
            if any(v is None for v in variants) or not leaves:
                continue
            for p, rank in leaves:
                prev = chosen.get(p)
                if prev is None or rank > prev[0]:
                    chosen[p] = (rank, key, tuple(variants))  # type: ignore[arg-type]
                elif rank == prev[0] and prev[1] != key:
                    self.err("S106", f"leaf {p} is bound twice, by '{prev[1]}' and '{key}'", path)
        for key, spec in table.items():
            for i, v in enumerate(spec if isinstance(spec, list) else [spec]):
                if not isinstance(v, dict):
                    continue
                for name in ("target", "origin", "center"):
                    raw = v.get(name)
                    for x in raw if isinstance(raw, list) else [raw]:
                        if isinstance(x, str) and x.startswith("start:"):
                            unbound = [p for p in self.leaves_for(x[6:].strip(), (), True) if p not in chosen]
                            if unbound:
                                where = ("actions", key, i, name) if isinstance(spec, list) else ("actions", key, name)
                                self.err("S107", f"'{x}': {', '.join(unbound)} commands nothing (bind it "
                                         "to know where it started)", where, value=True)
        order = [n.path for n in self.action_leaves]
        return tuple(ActionBinding(p, chosen[p][1], chosen[p][2]) for p in order if p in chosen)

    def command(self, spec: dict, path: tuple, key: str) -> CommandSpec | None:
        before = len(self.diags)
        raw = spec.get("command")
        kind: CommandKind | None = None
        if raw is not None:
            try:
                kind = CommandKind(raw)
            except ValueError:
                self.err("S107", f"unknown command {raw!r}", (*path, "command"),
                         _did_you_mean(str(raw), [k.value for k in CommandKind])
                         or f"commands: {', '.join(k.value for k in CommandKind)}", value=True)
                return None
        allowed = (*_COMMON_KEYS, *_KIND_KEYS[kind])
        what = f"a {kind.value} command" if kind else "an action binding without a command"
        self.unknown_keys(spec, allowed, path, what)
        kw: dict[str, Any] = {"kind": kind}
        if "when" in spec:
            text = spec["when"]
            if not isinstance(text, str):
                self.err("S110", "'when' must be a condition in quotes", (*path, "when"), value=True)
            else:
                kw["when"] = self.condition(text, (*path, "when"))
                kw["when_text"] = text
        kw["speed"] = self.number(spec, "speed", path, None)
        if "depth" in spec and "altitude" in spec:
            self.err("S107", "give 'depth' or 'altitude', not both", (*path, "altitude"))
        if "depth" in spec:
            kw["z"], kw["z_units"] = self.number(spec, "depth", path, 0.0), ZUnits.DEPTH
        elif "altitude" in spec:
            kw["z"], kw["z_units"] = self.number(spec, "altitude", path, 4.0), ZUnits.ALTITUDE
        elif kind in (CommandKind.STATION_KEEPING, CommandKind.SURFACE, CommandKind.IDLE):
            kw["z"], kw["z_units"] = 0.0, ZUnits.DEPTH
        for ev in ("on_start", "on_end"):
            kw[ev] = self.events(spec.get(ev, []), (*path, ev))
        if "record" in spec:
            if spec["record"] != "detections":
                self.err("S107", "'record' records \"detections\" (each detection delivered while "
                         "the action runs)", (*path, "record"), value=True)
            kw["record"] = RecordSpec(self.number(spec, "record_gate", path, None, positive=True),
                                      self.number(spec, "record_gate_timeout", path, 20.0, positive=True))
        elif "record_gate" in spec or "record_gate_timeout" in spec:
            self.err("S107", "'record_gate' belongs to 'record = \"detections\"'", path)
        if "done" in spec:
            try:
                kw["done"] = DoneKind(spec["done"])
            except ValueError:
                self.err("S107", f"'done' is one of {', '.join(d.value for d in DoneKind)}, not "
                         f"{spec['done']!r}", (*path, "done"), value=True)
        kw["done_margin"] = self.number(spec, "done_margin", path, 20.0)
        if kind is CommandKind.GOTO:
            if "through" in spec:
                if spec["through"] != "recorded":
                    self.err("S107", "'through' goes through \"recorded\" (the recorded points)",
                             (*path, "through"), value=True)
                if "target" in spec:
                    self.err("S107", "give 'target' or 'through', not both", (*path, "target"))
                part = self.var_name(spec, "part", path, int_only=True)
                parts = self.var_name(spec, "parts", path, int_only=True)
                if ("part" in spec) != ("parts" in spec):
                    self.err("S107", "'part' and 'parts' go together", path)
                order = spec.get("order", PathOrder.NEAREST_END.value)
                try:
                    porder = PathOrder(order)
                except ValueError:
                    self.err("S107", f"'order' is one of {', '.join(o.value for o in PathOrder)}",
                             (*path, "order"), value=True)
                    porder = PathOrder.NEAREST_END
                kw["path"] = PathSpec(part, parts, self.number(spec, "bin", path, 1, positive=True, integer=True),
                                      porder)
            elif "target" in spec:
                kw["target"] = self.points(spec["target"], (*path, "target"))
            else:
                self.err("S107", "a goto needs a 'target' (or 'through = \"recorded\"')", path)
            for k in ("part", "parts", "bin", "order"):
                if k in spec and "through" not in spec:
                    self.err("S107", f"'{k}' belongs to 'through'", (*path, k))
            kw["offset_right"] = self.number(spec, "offset_right", path, 0.0)
            kw["tolerance"] = self.number(spec, "tolerance", path, None, positive=True)
        elif kind is CommandKind.ROWS:
            if "origin" in spec:
                kw["origin"] = self.points(spec["origin"], (*path, "origin"))
            kw["bearing"] = self.bearing(spec, "bearing", path, Bearing())
            kw["back"] = self.number(spec, "back", path, 0.0)
            kw["left"] = self.number(spec, "left", path, 0.0)
            for k in ("width", "length"):
                if k not in spec:
                    self.err("S107", f"a rows command needs '{k}'", path)
            kw["width"] = self.number(spec, "width", path, 0.0)
            kw["length"] = self.number(spec, "length", path, 0.0, positive=True)
            kw["hstep"] = self.number(spec, "hstep", path, None, positive=True)
            kw["curve_right"] = self.flag(spec, "curve_right", path, True)
        elif kind is CommandKind.TRACKING:
            kw["offset"] = self.number(spec, "offset", path, 15.0)
            kw["bearing_hint"] = self.bearing(spec, "bearing_hint", path, Bearing(), allow_none=True)
        elif kind is CommandKind.STATION_KEEPING:
            if "center" in spec:
                kw["center"] = self.points(spec["center"], (*path, "center"))
            kw["radius"] = self.number(spec, "radius", path, 10.0, positive=True)
            kw["duration"] = self.number(spec, "duration", path, 0.0)
        if len(self.diags) > before:
            return None
        return CommandSpec(**kw)

    def var_name(self, spec: dict, key: str, path: tuple, int_only: bool = False) -> str | None:
        if key not in spec:
            return None
        v = spec[key]
        var = self.m.variables.get(v) if isinstance(v, str) else None
        if var is None:
            self.err("S110", f"'{key}' names a blackboard variable; no variable {v!r}", (*path, key),
                     _did_you_mean(str(v), self.m.variables), value=True)
            return None
        if int_only and not isinstance(var.type, IntType):
            self.err("S110", f"'{key}' needs an integer variable; '{v}' is {var.type}", (*path, key), value=True)
            return None
        return v

    def bearing(self, spec: dict, key: str, path: tuple, default: Bearing,
                allow_none: bool = False) -> Bearing | None:
        if key not in spec:
            return default
        v = spec[key]
        if v == "route":
            return Bearing(route=True)
        if allow_none and v == "none":
            return None
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return Bearing(route=False, degrees=float(v))
        also = ', "none"' if allow_none else ""
        self.err("S107", f"'{key}' is \"route\" (the prior route's bearing){also} or degrees, not {v!r}",
                 (*path, key), value=True)
        return default

    def points(self, v: Any, path: tuple) -> tuple[PointSource, ...]:
        items = v if isinstance(v, list) and v and not all(isinstance(x, (int, float)) for x in v) else [v]
        out = []
        for x in items:
            if isinstance(x, str) and x.startswith("start:"):
                leaves = tuple(self.leaves_for(x[6:].strip(), path, actions_only=True))
                if leaves:
                    out.append(PointSource(PointKind.START, leaves=leaves))
                continue
            if isinstance(x, str):
                try:
                    kind = PointKind(x)
                except ValueError:
                    kind = None
                if kind is None or kind in (PointKind.FIXED, PointKind.START):
                    names = [k.value for k in PointKind if k not in (PointKind.FIXED, PointKind.START)]
                    names.append("start:<action>")
                    self.err("S107", f"unknown point {x!r}", path,
                             _did_you_mean(x, names) or f"points: {', '.join(names)} or [north, east]",
                             value=True)
                    continue
                out.append(PointSource(kind))
            elif (isinstance(x, list) and len(x) == 2
                  and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in x)):
                out.append(PointSource(PointKind.FIXED, (float(x[0]), float(x[1]))))
            else:
                self.err("S107", f"a point is a name or [north, east] in metres, not {x!r}", path, value=True)
        return tuple(out)

    def events(self, v: Any, path: tuple) -> tuple[EventSpec, ...]:
        items = v if isinstance(v, list) else [v]
        out = []
        for x in items:
            if isinstance(x, str):
                try:
                    out.append(EventSpec(EventName(x)))
                except ValueError:
                    names = [e.value for e in EventName]
                    self.err("S107", f"unknown event {x!r}", path,
                             _did_you_mean(x, names) or f"events: {', '.join(names)} or {{ message = \"...\" }}",
                             value=True)
            elif isinstance(x, dict) and set(x) == {"message"} and isinstance(x["message"], str):
                out.append(EventSpec(message=x["message"]))
            else:
                self.err("S107", f"an event is a name or {{ message = \"...\" }}, not {x!r}", path, value=True)
        return tuple(out)

    def condition(self, text: str, path: tuple) -> Expr | None:
        """``a``, ``not a``, ``a == v``, ``a != v``, ``a < 3`` ... joined by ``and``, over the
        mission's variables (as a model expression, evaluated with the model's evaluator)."""
        parts = [p.strip() for p in re.split(r"\band\b", text)]
        out: Expr | None = None
        for part in parts:
            e = self._comparison(part, path)
            if e is None:
                return None
            out = e if out is None else Binary(BinOp.AND, out, e, type=BoolType())
        return out

    def _comparison(self, text: str, path: tuple) -> Expr | None:
        m = re.fullmatch(r"(not\s+)?([A-Za-z_][A-Za-z0-9_]*)\s*(?:(==|!=|<=|>=|<|>)\s*(\S+))?", text)
        if not m:
            self.err("S110", f"cannot read condition {text!r}", path,
                     "write `var`, `not var` or `var == value` (also != < <= > >=), joined by `and`",
                     value=True)
            return None
        neg, name, op, lit = m.groups()
        var = self.m.variables.get(name)
        if var is None:
            self.err("S110", f"no variable '{name}' in condition {text!r}", path,
                     _did_you_mean(name, self.m.variables), value=True)
            return None
        ref = VarRef(name, var.scope, type=var.type)
        if op is None:
            if not isinstance(var.type, BoolType):
                self.err("S110", f"'{name}' is {var.type}, not a boolean: compare it", path, value=True)
                return None
            return Unary(UnOp.NOT, ref, type=BoolType()) if neg else ref
        if neg:
            self.err("S110", f"write `not` before a boolean only: {text!r}", path, value=True)
            return None
        value: Expr
        t = var.type
        if isinstance(t, BoolType) and lit in ("true", "false"):
            value = BoolLit(lit == "true", type=t)
        elif isinstance(t, IntType) and re.fullmatch(r"-?\d+", lit):
            value = IntLit(int(lit), type=t)
        elif isinstance(t, EnumType) and lit in t.members:
            value = EnumLit(t.name, lit, type=t)
        else:
            self.err("S110", f"{lit!r} is not a value of '{name}' ({var.type})", path, value=True)
            return None
        if op in ("<", "<=", ">", ">=") and not isinstance(t, IntType):
            self.err("S110", f"'{op}' compares integers; '{name}' is {var.type}", path, value=True)
            return None
        return Binary(BinOp(op), ref, value, type=BoolType())

    # -- [hooks] --
    def hooks(self, data: Any) -> tuple[HookBinding, ...]:
        table = self.table(data, ("hooks",), "[hooks]")
        if table is None:
            return ()
        # every open choice of every action leaf: (path, definition, label) -> type
        points: dict[tuple[str, str], Type] = {}
        defs = self.m.action_defs
        for leaf in self.action_leaves:
            a = defs[leaf.definition]
            locals_ = {v.name: v.type for v in a.locals}
            for stmt in (*choices_of(a.body), *choices_of(a.on_halt)):
                if isinstance(stmt, Return):
                    points[(leaf.path, stmt.label)] = _STATUS
                elif isinstance(stmt, Assign):
                    t = locals_.get(stmt.target) or self.m.variables[stmt.target].type
                    points[(leaf.path, stmt.value.label)] = t  # type: ignore[union-attr]
        out = []
        answered: set[tuple[str, str]] = set()
        for key, spec in table.items():
            path = ("hooks", key)
            owner, _, label = key.rpartition(".")
            if not owner:
                self.err("S108", f"a hook is named '<definition or leaf path>.<label>', not '{key}'", path)
                continue
            leaves = [p for p, _ in self._resolve(owner, path, True)] if owner else []
            if not leaves:
                continue
            hit = [(p, label) for p in leaves if (p, label) in points]
            if not hit:
                labels = sorted({lb for (p, lb) in points if p in leaves})
                self.err("S108", f"'{owner}' has no open choice '{label}'", path,
                         f"its open choices: {', '.join(labels)}" if labels else f"'{owner}' decides everything itself")
                continue
            t = points[hit[0]]
            hb = self.hook(spec, path, key, tuple(p for p, _ in hit), label, t)
            if hb is not None:
                out.append(hb)
                answered.update(hit)
        for (p, label), t in points.items():
            if (p, label) not in answered:
                definition = self.m.node_by_path[p].definition  # type: ignore[attr-defined]
                self.diags.append(Diagnostic(
                    "S108", f"open choice '{label}' of {p} ({_type_text(t)}) has no hook",
                    self.loc.key(("hooks",)),
                    f"add `\"{definition}.{label}\" = ...` to [hooks] (a value, a list of "
                    "preferences, or { when = \"<signal>\", then = ..., else = ... })"))
        return tuple(out)

    def hook(self, spec: Any, path: tuple, key: str, paths: tuple[str, ...], label: str,
             t: Type) -> HookBinding | None:
        def prefs(v: Any, p: tuple) -> tuple[Any, ...] | None:
            items = v if isinstance(v, list) else [v]
            vals = tuple(self.constant(x, t, p) for x in items)
            return None if any(x is _BAD for x in vals) or not vals else vals

        if isinstance(spec, dict):
            self.unknown_keys(spec, ("when", "then", "else"), path, "a hook")
            if "when" not in spec or "then" not in spec or "else" not in spec:
                self.err("S108", "a decided hook needs 'when', 'then' and 'else'", path)
                return None
            when = self.source(spec["when"], (*path, "when"), BoolType(), f"hook '{key}'")
            then = prefs(spec["then"], (*path, "then"))
            orelse = prefs(spec["else"], (*path, "else"))
            if when is None or then is None or orelse is None:
                return None
            return HookBinding(key, paths, label, when, then, orelse)
        vals = prefs(spec, path)
        return None if vals is None else HookBinding(key, paths, label, None, vals)

    # -- [initial] --
    # -- [constants] --
    def constants(self, data: Any) -> tuple[tuple[str, Any], ...]:
        """The mission's `const`s set for flying. The mission must have been loaded with
        them (`binding_constants` reads them first; `api.bind` does), so that the code that
        flies and the model a user verifies with the same `-D` values are one."""
        table = self.table(data, ("constants",), "[constants]")
        if table is None:
            return ()
        out = []
        declared = {c.name: c for c in self.m.consts}
        for name, v in table.items():
            path = ("constants", name)
            c = declared.get(name)
            if c is None:
                self.err("S112", f"the mission has no constant '{name}'", path,
                         _did_you_mean(name, declared) or
                         (f"its constants: {', '.join(declared)}" if declared else "it declares no 'const'"))
                continue
            if isinstance(v, bool) != isinstance(c.value, bool) or not isinstance(v, (int, str)):
                self.err("S112", f"'{name}' is {type(c.value).__name__} in the mission, not "
                         f"{type(v).__name__}", path, value=True)
                continue
            out.append((name, v))
        return tuple(out)

    def initial(self, data: Any) -> tuple[tuple[str, Any], ...]:
        table = self.table(data, ("initial",), "[initial]")
        if table is None:
            return ()
        out = []
        local_types = {}
        for leaf in self.action_leaves:
            for v in self.m.action_defs[leaf.definition].locals:
                local_types[f"{leaf.path}.{v.name}"] = v.type
        for name, v in table.items():
            path = ("initial", name)
            var = self.m.variables.get(name)
            t = var.type if var is not None else local_types.get(name)
            if t is None:
                self.err("S102", f"no variable or local '{name}'", path,
                         _did_you_mean(name, [*self.m.variables, *local_types]))
                continue
            cv = self.constant(v, t, path)
            if cv is not _BAD:
                out.append((name, cv))
        return tuple(out)


_BAD = object()
_STATUS = object()  # the type of a status choice (statuses given as "success" ...)


def _type_text(t: Any) -> str:
    return "status (success, failure, running)" if t is _STATUS else str(t)


def parse_binding(text: str, mission: Mission, file: str = "<binding>") -> Binding:
    """The binding in TOML ``text`` for ``mission``; raises ``BtError`` listing every problem."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc).replace("\n", "\\n")
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        span = Span(int(m.group(1)), int(m.group(2)), int(m.group(1)), int(m.group(2)) + 1, file) if m else Span(file=file)
        raise BtError([Diagnostic("S100", f"not valid TOML: {re.sub(r' [(]at line.*[)]', '', msg)}", span)],
                      text) from None
    p = _Parser(mission, text, file)
    binding = p.parse(data)
    if p.diags:
        raise BtError(p.diags, text)
    return binding


def binding_constants(path: str | Path) -> dict[str, Any]:
    """The ``[constants]`` of a binding file, read before the mission is loaded (the
    mission's types depend on them); {} when the file or the table is missing or malformed
    (`load_binding` then reports the problem with its position)."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return {}
    table = data.get("constants", {})
    if not isinstance(table, dict):
        return {}
    return {k: v for k, v in table.items() if isinstance(v, (bool, int, str))}


def load_binding(path: str | Path, mission: Mission) -> Binding:
    """Read and check a binding file; a missing file is an ``S100`` diagnostic."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BtError([Diagnostic("S100", f"no binding file {p}", Span(file=str(p)),
                                  "write one (docs/simulator.md, 'Binding a mission') or pass --binding")]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BtError([Diagnostic("S100", f"cannot read binding file {p}: {exc}", Span(file=str(p)))]) from None
    return parse_binding(text, mission, str(p))


def default_binding_path(mission_path: str | Path) -> Path:
    """``<mission>.sim.toml`` next to the ``.bt`` file."""
    p = Path(mission_path)
    return p.with_name(p.stem + ".sim.toml")
