"""A `.bt` mission flying the simulated vehicle: the generated py_trees code, bound and monitored.

:class:`BoundMission` (a picklable ``ControllerFactory``) holds the mission model, its
:class:`~bt_dsl.sim.binding.Binding` and its generated package
(:mod:`bt_dsl.sim.generated`); each run gets a :class:`BoundController`, the runner's
``MissionController``. Every tick period (1 s by default: a timer of 30 ticks is 30 s)
the controller

1. **senses**: computes every environment variable from the runner's signals as the
   binding says. ``nav_done`` is refined per manoeuvre: it is the completion of the
   command of the action that issued the running one (for ``through`` paths, of the last
   waypoint; for ``done = "route_end"``, the vehicle past the prior route's end), and it
   is *consumed* once that action finished, so an action started in a later tick never
   sees a stale completion of another action's manoeuvre (one started in the same tick
   shares that tick's inputs: a mission must not trust ``nav_done`` in its first tick);
2. **ticks** the generated tree once (the generated ``Mission.sense``, which checks the
   environment's contract, then ``root.tick()``); a state the model's environment forbids
   is recorded as an assumption finding, then sensed unchecked so that the run goes on;
3. **monitors** the new state (:mod:`bt_dsl.sim.monitor`);
4. **commands**: the bound action that is RUNNING in this tick (the last one ticked if
   several are) gives the manoeuvre: its binding evaluated on the state after the tick
   (an alternative chosen by ``when``; ``position`` and ``detection`` points fixed when
   the action started; the prior route's bearing where asked). If no bound action runs,
   the manoeuvre that ran goes on (it holds its last set-point once done). Actions send
   their ``on_start`` events when they start (ticked after a tick in which they were not
   running), ``on_end`` events when they succeed, fail or are halted, and record
   detections while they run.

:func:`simulate_mission` runs one mission and computes its metrics; :func:`campaign`
runs many seeds on any executor.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import statistics
import time
import weakref
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bt_dsl.model import Mission
from bt_dsl.model.evaluate import evaluate
from bt_dsl.model.expr import Scope
from bt_dsl.model.types import BoolType, IntType, Status

from .binding import (
    ActionBinding,
    Bearing,
    Binding,
    CommandKind,
    CommandSpec,
    DoneKind,
    EventName,
    EventSpec,
    PathOrder,
    PointKind,
    PointSource,
    Rounding,
    SignalSpec,
    SignalType,
    SIGNAL_TYPES,
)
from .campaign import CampaignResult, ScenarioSpec, run_campaign
from .generated import GeneratedPackage, generated_package
from .maneuvers import Goto, Idle, ManeuverCommand, Rows, StationKeeping, Surface, Tracking, ZUnits
from .metrics import MissionMetrics, compute_metrics, survey_baseline
from .monitor import FindingKind, MissionMonitor, MonitorReport, Observation, VehicleState
from .params import SimParams
from .runner import Decision, Event, EventKind, MissionInfo, RunLog, Signals, Simulation
from .world import Point, Scenario

_EVENT_KIND = {
    EventName.CAMERA_ON: EventKind.CAMERA_ON,
    EventName.CAMERA_OFF: EventKind.CAMERA_OFF,
    EventName.SONAR_ON: EventKind.SONAR_ON,
    EventName.SONAR_OFF: EventKind.SONAR_OFF,
    EventName.RECORD_POINT: EventKind.RECORD_POINT,
}
_NAMESPACES = itertools.count()


# ---------------------------------------------------------------- route geometry


class Route:
    """The prior route (what the mission is told): nearest leg, bearing, past the end."""

    def __init__(self, points: Sequence[Point]) -> None:
        self.points = tuple(points)
        self.legs = []
        for a, b in zip(self.points, self.points[1:]):
            ln = math.hypot(b[0] - a[0], b[1] - a[1])
            if ln > 0:
                self.legs.append((a, (b[0] - a[0]) / ln, (b[1] - a[1]) / ln, ln))

    def nearest(self, p: Point) -> tuple[int, float]:
        """(leg index, unclamped along-track position on it) of the leg nearest ``p``."""
        best = (math.inf, 0, 0.0)
        for i, (a, un, ue, ln) in enumerate(self.legs):
            x = (p[0] - a[0]) * un + (p[1] - a[1]) * ue
            xc = min(max(x, 0.0), ln)
            d = math.hypot(p[0] - a[0] - un * xc, p[1] - a[1] - ue * xc)
            if d < best[0]:
                best = (d, i, x)
        return best[1], best[2]

    def bearing(self, p: Point) -> float:
        """The bearing (radians) of the leg nearest ``p`` (0 for a route of one point)."""
        if not self.legs:
            return 0.0
        i, _ = self.nearest(p)
        _, un, ue, _ = self.legs[i]
        return math.atan2(ue, un)

    def past_end(self, p: Point, margin: float) -> bool:
        if not self.legs:
            return False
        i, x = self.nearest(p)
        return i == len(self.legs) - 1 and x >= self.legs[-1][3] + margin


# ---------------------------------------------------------------- signal readers


class _Reader:
    """Reads one value (an environment variable, a hook's condition) from the signals."""

    def __init__(self, spec: SignalSpec, target: Any) -> None:
        self.spec = spec
        self.target = target
        self.kind = SIGNAL_TYPES.get(spec.signal)
        self.last_true = -math.inf
        self.history: deque[tuple[float, Point]] = deque()
        # the common case, a boolean signal as it is, without the general path
        self.plain = (not spec.is_constant and spec.signal != "nav_done" and spec.compare is None
                      and spec.confirm is None and spec.mapping is None and spec.scale is None
                      and spec.hold is None and self.kind is SignalType.BOOL)

    def __call__(self, s: Signals, nav_done: bool) -> Any:
        spec = self.spec
        if self.plain:
            return (not s[spec.signal]) if spec.negate else bool(s[spec.signal])
        if spec.is_constant:
            return spec.value
        v = nav_done if spec.signal == "nav_done" else s[spec.signal]
        if spec.compare is not None:
            return spec.compare.test(float(v), spec.threshold)  # type: ignore[arg-type]
        if spec.confirm is not None:
            return self._confirmed(float(s["time"]), v)  # type: ignore[arg-type]
        if spec.mapping is not None:
            return dict(spec.mapping).get(str(v), spec.default)
        if spec.scale is not None:
            x = float(v) * spec.scale + spec.offset  # type: ignore[arg-type]
            r = spec.rounding
            n = math.floor(x + 0.5) if r is Rounding.NEAREST else math.floor(x) if r is Rounding.FLOOR else math.ceil(x)
            if spec.clamp and isinstance(self.target, IntType):
                n = min(max(n, self.target.lo), self.target.hi)
            return int(n)
        if self.kind is SignalType.POINTS:
            b = bool(v)
        elif self.kind is SignalType.POINT:
            b = v is not None
        else:
            b = bool(v)
        if spec.hold is not None:
            t = float(s["time"])  # type: ignore[arg-type]
            if b:
                self.last_true = t
            b = t - self.last_true <= spec.hold
        return (not b) if spec.negate else b

    def _confirmed(self, t: float, detections: Sequence[Point]) -> bool:
        """A detection of this tick with ``confirm`` detections (itself included) within
        ``radius`` m delivered in the last ``window`` s: one false positive (about one a
        minute, anywhere in the swath) does not count as the pipe."""
        spec = self.spec
        hist = self.history
        while hist and t - hist[0][0] > spec.window:
            hist.popleft()
        for p in detections:
            hist.append((t, p))
        r = spec.radius
        for p in detections:
            close = sum(1 for _, q in hist if math.hypot(p[0] - q[0], p[1] - q[1]) <= r)
            if close >= (spec.confirm or 1):
                return True
        return False


# ---------------------------------------------------------------- per-leaf state


class _LeafState:
    """What the controller keeps about one bound action leaf."""

    def __init__(self, binding: ActionBinding, name: str) -> None:
        self.binding = binding
        self.path = binding.path
        self.name = name
        self.running = False  # RUNNING at the end of the previous tick
        self.variant: CommandSpec | None = None
        self.position: Point = (0.0, 0.0)  # latched when the action started
        self.detection: Point | None = None
        self.path_points: list[Point] = []
        self.part: tuple[int, int] | None = None
        self.waypoints: list[Point] = []
        self.wp = 0
        self.running_since: float | None = None
        self.started = -math.inf  # time of the latest start
        self.active_ticks = 0


class _Tick:
    """The state after one tick of the generated code (its `TickRecord`, with the statuses
    of the nodes ticked only: a node not in ``status`` was not ticked)."""

    __slots__ = ("tick", "env", "blackboard", "status")

    def __init__(self, tick: int, env: dict, blackboard: dict, status: dict[str, Any]) -> None:
        self.tick, self.env, self.blackboard, self.status = tick, env, blackboard, status


class _Frame:
    """Evaluates a binding's ``when`` on a generated-code trace record (after the tick)."""

    __slots__ = ("env", "bb")

    def __init__(self, env: Mapping[str, Any], bb: Mapping[str, Any]) -> None:
        self.env, self.bb = env, bb

    def var(self, name: str, scope: Scope) -> Any:
        return self.env[name] if scope is Scope.ENVIRONMENT else self.bb[name]

    def param(self, name: str) -> Any:
        raise LookupError(name)

    def status(self, path: str) -> Status:
        raise LookupError(path)


# ---------------------------------------------------------------- the controller


class BoundController:
    """The runner's ``MissionController`` for one run of a bound mission."""

    def __init__(self, bound: BoundMission, info: MissionInfo) -> None:
        self.bound = bound
        self.info = info
        self.route = Route(info.prior_route)
        self.params = bound.params
        self.package = bound.package.load()
        self.runtime = bound.package.runtime
        rt = self.runtime
        self._status = {s: Status(rt.STATUS_NAME[s]) for s in rt.STATUS_BY_NAME.values()}
        self._running = rt.Status.RUNNING
        self._invalid = rt.Status.INVALID
        self._finished = (rt.Status.SUCCESS, rt.Status.FAILURE)
        m = bound.mission
        self.model = m
        types = {v.name: v.type for v in m.environment.vars}
        self.readers = [(e.variable, _Reader(e.source, types[e.variable])) for e in bound.binding.environment]
        self.leaves = [
            _LeafState(a, m.node_by_path[a.path].name)  # type: ignore[attr-defined]
            for a in bound.binding.actions
        ]
        self.monitor = MissionMonitor(m, bound.binding.expect_violated, bound.binding.skip)
        self.mission: Any = None
        self.ticks = 0
        self.owner: _LeafState | None = None
        self.command: ManeuverCommand | None = None
        self.consumed = False
        self.recorded: list[Point] = []
        self._last_record_t = -math.inf
        self.trace: list[dict[str, Any]] = []
        self.finished = False
        self._signals: Signals = {}
        self._nav_done = False
        self._finalizer: Any = None
        self.tree_s = 0.0  # wall time in the generated code (sense + tick) ...
        self.controller_s = 0.0  # ... and in the whole controller, for the speed benchmark

    # -- set-up at the first tick --
    def _start(self, env: dict[str, Any], vehicle: Callable[[], VehicleState]) -> None:
        rt = self.runtime
        b = self.bound.binding
        given = dict(b.initial)
        initial = {}
        for v in self.package.Mission.ENVIRONMENT:
            if v.name in given:
                initial[v.name] = given[v.name]
            elif v.initial_allowed is not None:
                initial[v.name] = env[v.name]
            elif env[v.name] != v.initial:
                self.monitor.finding(
                    FindingKind.ASSUMPTION, 0, None, vehicle(),
                    f"state 0: the model starts with {v.name}={rt.describe(v.initial)}, the simulator "
                    f"senses {rt.describe(env[v.name])}")
        for k, v in given.items():
            if k not in initial:
                initial[k] = v
        hooks = rt.Hooks()
        for h in b.hooks:
            reader = _Reader(h.when, BoolType()) if h.when is not None else None
            for p in h.paths:
                hooks[f"{p}.{h.label}"] = self._hook(h.then, h.orelse, reader)
        self.mission = self._create(initial, hooks, vehicle)
        self._finalizer = weakref.finalize(self, self.mission.close)
        mission = self.mission
        self._node_of = mission.node_by_path
        self._path_of = mission.path_of
        bb_cls = rt.py_trees.blackboard.Blackboard
        self._storage = bb_cls.storage
        self._bb_keys = tuple((v.name, bb_cls.absolute_name(mission.namespace, v.name))
                              for v in self.package.Mission.BLACKBOARD)
        rec = mission.record()
        self.monitor.observe(self._observation(rec), None, vehicle)

    def _create(self, initial: dict[str, Any], hooks: Any, vehicle: Callable[[], VehicleState]) -> Any:
        """The generated `Mission`; if the sensed initial state breaks the model's
        environment (an `assume`), that is a finding and the first initial state the model
        allows is used instead."""
        rt = self.runtime
        cls = self.package.Mission
        namespace = f"/bt_sim_{os.getpid()}_{next(_NAMESPACES)}"
        try:
            return cls(provider=self._provide, hooks=hooks, initial=initial, namespace=namespace)
        except (rt.EnvironmentViolation, rt.ContractViolation) as exc:
            self.monitor.finding(FindingKind.ASSUMPTION, 0, None, vehicle(), f"state 0: {exc}")
        open_vars = [v for v in cls.ENVIRONMENT if v.initial_allowed is not None and v.name not in dict(
            self.bound.binding.initial)]
        for combo in itertools.islice(itertools.product(*(v.initial_allowed for v in open_vars)), 4096):
            trial = {**initial, **{v.name: x for v, x in zip(open_vars, combo)}}
            namespace = f"/bt_sim_{os.getpid()}_{next(_NAMESPACES)}"
            try:
                return cls(provider=self._provide, hooks=hooks, initial=trial, namespace=namespace)
            except (rt.EnvironmentViolation, rt.ContractViolation):
                continue
        raise rt.EnvironmentViolation("no initial environment state satisfies the model's assumes")

    def _hook(self, then: tuple, orelse: tuple, reader: _Reader | None) -> Callable[[Any], Any]:
        rt = self.runtime

        def value(v: Any) -> Any:
            return rt.STATUS_BY_NAME[v.value] if isinstance(v, Status) else v

        then_v = tuple(value(v) for v in then)
        else_v = tuple(value(v) for v in orelse)

        def answer(choice: Any) -> Any:
            prefs = then_v
            if reader is not None and not reader(self._signals, self._nav_done):
                prefs = else_v
            for v in prefs:
                if rt.is_allowed(v, choice.allowed):
                    return v
            return prefs[0]  # not allowed here: the generated code reports the contract broken

        return answer

    def _provide(self, tick: int) -> dict[str, Any]:
        return self._env

    def _observation(self, rec: Any) -> Observation:
        return Observation(rec.tick, rec.env, rec.blackboard, rec.status, self._status)

    # -- one tick --
    def tick(self, signals: Signals) -> Decision:
        t0 = time.perf_counter()
        try:
            return self._tick(signals)
        finally:
            self.controller_s += time.perf_counter() - t0

    def _tick(self, signals: Signals) -> Decision:
        if self.finished:
            return Decision(finished=True)
        self._signals = signals
        t = float(signals["time"])  # type: ignore[arg-type]

        def vehicle() -> VehicleState:
            return VehicleState.from_signals(signals)

        nav_done = self._sense_nav_done(signals)
        self._nav_done = nav_done
        env = {name: r(signals, nav_done) for name, r in self.readers}
        self._env = env
        if self.mission is None:
            self._start(env, vehicle)
        k = self.ticks + 1
        rt = self.runtime
        t_tree = time.perf_counter()
        try:
            rec = self._step(k, t, vehicle)
        except rt.MissionError as exc:
            self.monitor.finding(FindingKind.FAULT, k, t, vehicle(), str(exc))
            self.ticks = k
            self.trace.append({"tick": k, "env": dict(env), "fault": str(exc)})
            self._finish()
            return Decision(finished=True)
        self.tree_s += time.perf_counter() - t_tree
        self.ticks = k
        self.monitor.observe(self._observation(rec), t, vehicle)
        events, finished = self._act(rec, signals, t)
        self.trace.append({
            "tick": k,
            "env": rec.env,
            "blackboard": rec.blackboard,
            "running": [ls.path for ls in self.leaves if ls.running],
            "owner": self.owner.path if self.owner is not None else None,
        })
        if finished:
            self._finish()
        return Decision(self.command, tuple(events), finished)

    def _step(self, k: int, t: float, vehicle: Callable[[], VehicleState]) -> _Tick:
        """Sense and tick the generated tree once, observed: what `Mission.step()` does, as
        the backend documents it for drivers that tick the root themselves (`sense`, then
        `root.tick()`, the statuses of the nodes it yields), without building the record of
        every node (read lazily instead)."""
        rt = self.runtime
        mission = self.mission
        env = self._env
        mission.context.tick = k
        try:
            mission.sense(env, k)
            self.monitor.clear_finding(FindingKind.ASSUMPTION)
        except (rt.EnvironmentViolation, rt.ContractViolation) as exc:
            if isinstance(exc, rt.ContractViolation) and exc.leaf != "environment":
                raise
            # The world left the environment the mission was verified in: say so, and run
            # on with what was sensed (the tree still gets its inputs, unchecked).
            self.monitor.finding(FindingKind.ASSUMPTION, k, t, vehicle(), str(exc))
            mission.check_environment = False
            try:
                mission.sense(env, k)
            finally:
                mission.check_environment = True
        # Path -> the status each node returned when it was ticked in this tick (what the
        # generated TickObserver records; halts are worked out per bound leaf in _act).
        status: dict[str, Any] = {}
        path_of = self._path_of
        for node in mission.root.tick():
            status[path_of[node]] = node.status
        mission.ticks = k
        storage = self._storage
        bb = {key: storage[a] for key, a in self._bb_keys}
        return _Tick(k, env, bb, status)

    def _sense_nav_done(self, s: Signals) -> bool:
        raw = bool(s["nav_done"])
        ls = self.owner
        if ls is None or ls.variant is None:
            return raw and not self.consumed
        spec = ls.variant
        if spec.done is DoneKind.NEVER:
            done = False
        elif spec.done is DoneKind.ROUTE_END:
            done = self.route.past_end(s["position"], spec.done_margin)  # type: ignore[arg-type]
        elif spec.path is not None:
            if raw and not self.consumed and ls.wp < len(ls.waypoints):
                ls.wp += 1  # this waypoint reached: the command after the tick is the next one
            done = ls.wp >= len(ls.waypoints)
        else:
            done = raw
        return done and not self.consumed

    def _act(self, rec: Any, s: Signals, t: float) -> tuple[list[Event], bool]:
        status = rec.status
        running, finishing = self._running, self._finished
        frame = _Frame(rec.env, rec.blackboard)
        ends: list[Event] = []  # of actions that ran before this tick
        starts: list[Event] = []
        late_ends: list[Event] = []  # of actions that started and ended in this tick
        records: list[Event] = []
        owner_candidate: _LeafState | None = None
        finished = False
        for ls in self.leaves:
            st = status.get(ls.path)
            ticked = st is not None
            was_running = ls.running
            if ticked and not was_running:
                # started in this tick: fix the points it refers to
                ls.position = s["position"]  # type: ignore[assignment]
                ls.detection = s["last_detection"]  # type: ignore[assignment]
                ls.path_points = []
                ls.part = None
                ls.running_since = t
                ls.started = t
                ls.variant = self._variant(ls, frame)
                if ls.variant is not None:
                    if ls.variant.path is not None:
                        ls.path_points = self._recorded_path(ls.variant, ls.position)
                    starts.extend(_events(ls.variant.on_start))
            elif ticked:
                ls.variant = self._variant(ls, frame)
            if ticked:
                ls.active_ticks += 1
                if ls.variant is not None and ls.variant.record is not None:
                    records.extend(self._record(ls.variant, s, t))
            # halted as the generated TickObserver defines it: stopped to INVALID while running
            halted = (ls.running or st == running) and st not in finishing and \
                self._node_of[ls.path].status == self._invalid
            if st in finishing or halted:
                if ls.variant is not None and (was_running or ticked):
                    (ends if was_running else late_ends).extend(_events(ls.variant.on_end))
                if ls is self.owner:
                    self.consumed = True  # its completion is used up; nobody else may see it
            ls.running = st == running and not halted
            if not ls.running:
                ls.running_since = None
            if ls.running and ls.variant is not None and ls.variant.kind is not None:
                owner_candidate = ls
        if owner_candidate is not None:
            cmd = self._command(owner_candidate, rec.blackboard, s)
            if cmd is not None:
                if cmd != self.command:
                    self.consumed = False
                elif owner_candidate is not self.owner:
                    self.consumed = False
                self.owner = owner_candidate
                self.command = cmd
        b = self.bound.binding
        for ls in self.leaves:
            if ls.path in b.finish_actions and ls.running_since is not None and t - ls.running_since >= b.finish_after:
                finished = True
        if b.finish_on_root and status.get(self.package.tree.NODE_PATHS[0]) in finishing:
            finished = True
        return ends + starts + late_ends + records, finished

    def _variant(self, ls: _LeafState, frame: _Frame) -> CommandSpec | None:
        for v in ls.binding.variants:
            if v.when is None or evaluate(v.when, frame):
                return v
        return None

    def _record(self, spec: CommandSpec, s: Signals, t: float) -> list[Event]:
        out = []
        gate = spec.record.gate if spec.record else None
        for p in s["detections"]:  # type: ignore[union-attr]
            if gate is not None and self.recorded and t - self._last_record_t <= spec.record.gate_timeout:  # type: ignore[union-attr]
                q = self.recorded[-1]
                if math.hypot(p[0] - q[0], p[1] - q[1]) > gate:
                    continue
            self.recorded.append(p)
            self._last_record_t = t
            out.append(Event(EventKind.RECORD_POINT, p))
        return out

    def _recorded_path(self, spec: CommandSpec, position: Point) -> list[Point]:
        n = spec.path.bin if spec.path else 1
        pts = self.recorded
        bins = []
        for i in range(0, len(pts), n):
            group = pts[i:i + n]
            bins.append((statistics.median(q[0] for q in group), statistics.median(q[1] for q in group)))
        if spec.path and spec.path.order is PathOrder.NEAREST_END and len(bins) > 1:
            d0 = math.hypot(bins[0][0] - position[0], bins[0][1] - position[1])
            d1 = math.hypot(bins[-1][0] - position[0], bins[-1][1] - position[1])
            if d1 < d0:
                bins.reverse()
        return bins

    # -- commands --
    def _point(self, ls: _LeafState, chain: Sequence[PointSource]) -> Point:
        for src in chain:
            k = src.kind
            if k is PointKind.POSITION:
                return ls.position
            if k is PointKind.DETECTION and ls.detection is not None:
                return ls.detection
            if k is PointKind.LAST_RECORDED and self.recorded:
                return self.recorded[-1]
            if k is PointKind.FIRST_RECORDED and self.recorded:
                return self.recorded[0]
            if k is PointKind.ROUTE_START and self.route.points:
                return self.route.points[0]
            if k is PointKind.ROUTE_END and self.route.points:
                return self.route.points[-1]
            if k is PointKind.FIXED and src.fixed is not None:
                return src.fixed
            if k is PointKind.START:
                started = [x for x in self.leaves if x.path in src.leaves and x.started > -math.inf]
                if started:
                    return max(started, key=lambda x: x.started).position
        return ls.position  # nothing of the list is known (yet): where the action started

    def _bearing(self, b: Bearing, at: Point) -> float:
        return self.route.bearing(at) if b.route else math.radians(b.degrees)

    def _command(self, ls: _LeafState, bb: Mapping[str, Any], s: Signals) -> ManeuverCommand | None:
        spec = ls.variant
        if spec is None or spec.kind is None:
            return None
        p = self.params
        kind = spec.kind
        moving = kind not in (CommandKind.SURFACE, CommandKind.IDLE)
        speed = spec.speed if spec.speed is not None else (p.vehicle.cruise_speed if moving else 0.0)
        if spec.z is None:
            z, units = p.sonar.recommended_altitude, ZUnits.ALTITUDE
        else:
            z, units = spec.z, spec.z_units
        common = {"speed": speed, "z": z, "z_units": units}
        if kind is CommandKind.GOTO:
            if spec.path is not None:
                wps = self._waypoints(ls, spec, bb)
                if ls.wp >= len(wps):
                    return self.command  # nothing (left) to visit: keep what runs
                return Goto(target=wps[ls.wp], tolerance=spec.tolerance, **common)
            target = self._point(ls, spec.target)
            if spec.offset_right:
                b = self.route.bearing(target)
                target = (target[0] - spec.offset_right * math.sin(b), target[1] + spec.offset_right * math.cos(b))
            return Goto(target=_round_point(target), tolerance=spec.tolerance, **common)
        if kind is CommandKind.ROWS:
            o = self._point(ls, spec.origin)
            b = self._bearing(spec.bearing, o)
            hn, he = math.cos(b), math.sin(b)
            rn, re = -he, hn
            origin = (o[0] - spec.back * hn - spec.left * rn, o[1] - spec.back * he - spec.left * re)
            hstep = spec.hstep if spec.hstep is not None else p.sonar.full_coverage_lane_spacing
            return Rows(origin=_round_point(origin), bearing_deg=round(math.degrees(b), 1), width=spec.width,
                        length=spec.length, hstep=hstep, curve_right=spec.curve_right, **common)
        if kind is CommandKind.TRACKING:
            hint = None
            if spec.bearing_hint is not None:
                # rounded: a command equal to the running one keeps it (and its track) running
                hint = float(round(math.degrees(self._bearing(spec.bearing_hint, s["position"]))))  # type: ignore[arg-type]
            return Tracking(offset=spec.offset, bearing_hint_deg=hint, **common)
        if kind is CommandKind.STATION_KEEPING:
            c = self._point(ls, spec.center)
            return StationKeeping(center=_round_point(c), radius=spec.radius, duration=spec.duration, **common)
        if kind is CommandKind.SURFACE:
            return Surface(speed=speed)
        return Idle()

    def _waypoints(self, ls: _LeafState, spec: CommandSpec, bb: Mapping[str, Any]) -> list[Point]:
        path = spec.path
        assert path is not None
        pts = ls.path_points
        if path.part is not None and path.parts is not None:
            part, parts = int(bb[path.part]), int(bb[path.parts])
        else:
            part, parts = 0, 1
        if (part, parts) != ls.part:
            ls.part = (part, parts)
            ls.wp = 0
            if parts <= 0 or not 0 <= part < parts:
                ls.waypoints = []
            else:
                lo = round(part * len(pts) / parts)
                hi = round((part + 1) * len(pts) / parts)
                ls.waypoints = pts[lo:hi]
        return ls.waypoints

    # -- the end --
    def _finish(self) -> None:
        self.finished = True
        if self._finalizer is not None:
            self._finalizer()

    def close(self) -> None:
        """Unregister the mission's blackboard (done by itself at the end of a run)."""
        if self._finalizer is not None:
            self._finalizer()

    def report(self) -> MonitorReport:
        return self.monitor.report()

    def run_metrics(self) -> dict[str, Any]:
        """Numbers for the campaign summary, next to the simulator's metrics."""
        r = self.report()
        period = self.params.runner.tick_period
        out: dict[str, Any] = {
            "monitor_violations": r.violations,
            "expected_violations": r.expected_violations,
            "assumption_violations": r.assumption_violations,
            "mission_faults": r.faults,
            "ticks": self.ticks,
            "recorded": len(self.recorded),
        }
        names = [ls.name for ls in self.leaves]
        for ls in self.leaves:
            label = ls.name if names.count(ls.name) == 1 else ls.path
            out[f"active_s.{label}"] = ls.active_ticks * period
        return out

    def attach_trace(self, log: RunLog) -> None:
        """Add the mission's side of each tick (environment, blackboard, running actions)
        and the monitor report to the run's log."""
        for rec, item in zip(log.ticks, self.trace):
            rec["mission"] = item
        log.header["mission"] = {"name": self.model.name, "source": self.model.source,
                                 "package": self.bound.package.name,
                                 "binding": self.bound.binding.source}
        log.header["monitor"] = self.report().to_json()


def _events(specs: Iterable[EventSpec]) -> list[Event]:
    out = []
    for e in specs:
        if e.name is not None:
            out.append(Event(_EVENT_KIND[e.name]))
        else:
            out.append(Event(EventKind.MESSAGE, text=e.message))
    return out


def _round_point(p: Point) -> Point:
    # Centimetres: commands built from the same inputs compare equal, so they keep running.
    return (round(float(p[0]), 2), round(float(p[1]), 2))


# ---------------------------------------------------------------- the factory and runs


@dataclass(frozen=True)
class BoundMission:
    """A mission with its binding and generated code: a picklable ``ControllerFactory``."""

    mission: Mission
    binding: Binding
    package: GeneratedPackage
    params: SimParams = dataclasses.field(default_factory=SimParams)

    @classmethod
    def create(cls, mission: Mission, binding: Binding, params: SimParams | None = None) -> BoundMission:
        params = params or SimParams()
        if binding.tick_period is not None:
            params = dataclasses.replace(params, runner=dataclasses.replace(params.runner,
                                                                            tick_period=binding.tick_period))
        return cls(mission, binding, generated_package(mission), params)

    def __call__(self, info: MissionInfo) -> BoundController:
        return BoundController(self, info)


@dataclass
class SimulationRun:
    """One simulated run of a bound mission: the log, the metrics and the monitor report."""

    scenario: Scenario
    seed: int
    log: RunLog
    metrics: MissionMetrics
    monitor: MonitorReport
    run_metrics: dict[str, Any]
    bound: BoundMission
    wall_s: float
    """Wall time of the run (the simulation with the controller; not the metrics)."""
    tree_s: float = 0.0
    """... of which in the generated code (sensing and ticking the tree) ..."""
    controller_s: float = 0.0
    """... and in the whole controller (binding, monitors, generated code)."""

    @property
    def ok(self) -> bool:
        """No monitor violation (of a spec that should hold), assumption break, fault, or
        safety event."""
        return self.monitor.ok and self.metrics.safe

    def plot(self, path: str | Path, title: str | None = None) -> Path:
        from .plot import plot_run

        return plot_run(self.log, self.scenario, path, title=title or
                        f"{self.bound.mission.name} in {self.scenario.name} (seed {self.seed})")

    def to_json(self) -> dict[str, Any]:
        return {
            "mission": self.bound.mission.name,
            "binding": self.bound.binding.source,
            "constants": self.bound.mission.overridden_json(),
            "scenario": self.scenario.name,
            "seed": self.seed,
            "wall_s": self.wall_s,
            "metrics": {**self.metrics.as_dict(), **self.run_metrics},
            "monitor": self.monitor.to_json(),
        }


def simulate_mission(
    bound: BoundMission,
    scenario: Scenario,
    seed: int | None = None,
    max_time: float | None = None,
    baseline: bool = True,
) -> SimulationRun:
    """Run ``bound`` once in ``scenario`` (``seed``: the run's noise; default the scenario's)."""
    sim = Simulation(scenario, bound.params, seed)
    ctrl = bound(sim.info)
    t0 = time.perf_counter()
    try:
        log = sim.run(ctrl, max_time)
    finally:
        ctrl.close()
    wall = time.perf_counter() - t0
    ctrl.attach_trace(log)
    base = survey_baseline(scenario, bound.params) if baseline else None
    metrics = compute_metrics(log, scenario, bound.params, base)
    return SimulationRun(scenario, sim.seed, log, metrics, ctrl.report(), ctrl.run_metrics(), bound, wall,
                         ctrl.tree_s, ctrl.controller_s)


@dataclass(frozen=True)
class FixedScenario:
    """The same scenario for every seed of a campaign (only the run's noise changes)."""

    scenario: Scenario

    def __call__(self, seed: int) -> Scenario:
        return self.scenario


def campaign(
    bound: BoundMission,
    scenario: ScenarioSpec,
    seeds: Iterable[int],
    *,
    executor: Executor | None = None,
    jobs: int = 2,
    progress: Callable[[int, int, Any], None] | None = None,
    baseline: bool = True,
    max_time: float | None = None,
) -> CampaignResult:
    """Monte-Carlo runs of ``bound`` over ``seeds`` (see :func:`bt_dsl.sim.campaign.run_campaign`);
    each run's metrics include the controller's (:meth:`BoundController.run_metrics`)."""
    return run_campaign(scenario, bound, seeds, bound.params, executor=executor, jobs=jobs,
                        progress=progress, baseline=baseline, max_time=max_time)


@dataclass(frozen=True)
class CampaignReport:
    """A campaign of a bound mission: the runs, their summary and the monitors' verdicts."""

    result: CampaignResult
    mission: str
    scenario: str
    seeds: tuple[int, ...]
    jobs: int
    wall_s: float
    #: the constants flown with values other than the file's (`Mission.overridden_json()`)
    constants: dict[str, Any] = dataclasses.field(default_factory=dict)

    def _count(self, metric: str) -> int:
        return sum(1 for r in self.result.runs if r.metrics and r.metrics.get(metric))

    @property
    def runs_with_violations(self) -> int:
        return self._count("monitor_violations")

    @property
    def runs_with_assumption_violations(self) -> int:
        return self._count("assumption_violations")

    @property
    def runs_with_faults(self) -> int:
        return self._count("mission_faults")

    @property
    def ok(self) -> bool:
        r = self.result
        return (r.failures == 0 and r.unsafe == 0 and self.runs_with_violations == 0
                and self.runs_with_assumption_violations == 0 and self.runs_with_faults == 0)

    def to_json(self) -> dict[str, Any]:
        r = self.result
        return {
            "mission": self.mission,
            "constants": self.constants,
            "scenario": self.scenario,
            "seeds": list(self.seeds),
            "jobs": self.jobs,
            "wall_s": self.wall_s,
            "failures": r.failures,
            "unsafe": r.unsafe,
            "runs_with_monitor_violations": self.runs_with_violations,
            "runs_with_assumption_violations": self.runs_with_assumption_violations,
            "runs_with_faults": self.runs_with_faults,
            "summary": {k: dataclasses.asdict(v) for k, v in r.summary.items()},
            "runs": [{"seed": x.seed, "wall_s": x.wall_s, "error": x.error, "metrics": x.metrics}
                     for x in r.runs],
        }
