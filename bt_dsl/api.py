"""The library API. Every CLI command is a thin wrapper over a function here.

>>> import bt_dsl
>>> m = bt_dsl.load("mission demo\\nblackboard { n: int 0..3 = 0 }\\n"
...                 "action Inc writes n { if n < 3 { n := n + 1 } return success }\\n"
...                 "tree sequence(memory) main { Inc }\\n")
>>> [n.path for n in m.nodes]
['main', 'main/Inc']
"""

from __future__ import annotations

import os
from dataclasses import replace
from collections.abc import Mapping  # noqa: F401 - named in the Constants alias
from pathlib import Path

from bt_dsl.errors import BtError, Diagnostic, Span
from bt_dsl.frontend.builder import build
from bt_dsl.frontend.parser import too_deep
from bt_dsl.model import Mission
from bt_dsl.model.printer import format_mission, value_text
from bt_dsl.passes import analyse

Source = str | os.PathLike


def read_source(path: str | os.PathLike) -> str:
    """The text of a `.bt` file, or `BtError` (E000) for a file that is missing or not text."""
    p = str(path)
    try:
        data = Path(p).read_bytes()
    except FileNotFoundError:
        raise BtError([Diagnostic("E000", f"no such file: {p}", Span(file=p),
                                  "check the path; .bt files are plain UTF-8 text")]) from None
    except IsADirectoryError:
        raise BtError([Diagnostic("E000", f"{p} is a directory, not a .bt file", Span(file=p))]) from None
    except OSError as exc:
        raise BtError([Diagnostic("E000", f"cannot read {p}: {exc.strerror}", Span(file=p))]) from None
    if b"\0" in data[:65536]:
        raise BtError([Diagnostic("E000", f"{p} is a binary file, not .bt text", Span(file=p),
                                  "give the path of a .bt source file")])
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        col = len(before) - (before.rfind(b"\n") + 1) + 1
        raise BtError([Diagnostic("E000", f"byte 0x{data[exc.start]:02x} is not UTF-8",
                                  Span(line, col, line, col + 1, p),
                                  "save the file as UTF-8")]) from None
    return text


def _text_and_name(source: Source, name: str | None) -> tuple[str, str]:
    if isinstance(source, os.PathLike):
        return read_source(source), name or str(source)
    if "\n" in source or "{" in source or not (source.endswith(".bt") or os.path.exists(source)):
        return source, name or "<input>"
    return read_source(source), name or source


#: compile-time constant values: {name: value}, a value being an int, a bool or .bt text
#: (`20`, `true`, `Phase.search`, `2 * OTHER`)
Constants = "Mapping[str, int | bool | str] | None"


def parse_constants(options: "list[str] | tuple[str, ...]", where: str = "-D") -> dict[str, str]:
    """`NAME=VALUE` strings (the CLI's `-D`) as a dict; raises `BtError` (E153) for one
    without `=` or a name."""
    out: dict[str, str] = {}
    for opt in options:
        name, sep, value = opt.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise BtError([Diagnostic("E153", f"{where} {opt}: expected NAME=VALUE", Span(file=where),
                                      "e.g. -D LOSS_TICKS=20 (repeat -D for several constants)")])
        out[name.strip()] = value.strip()
    return out


def _overrides(constants, path: str) -> dict:
    """Each compile-time constant value parsed as a .bt expression (the frontend's own
    grammar, so `-D` accepts exactly what a `const` declaration does)."""
    from bt_dsl.passes import ConstOverride

    out, diags = {}, []
    for name, value in (constants or {}).items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        option = f"-D {name}={text}"
        try:
            built = build(f"const {name} = {text}", option)
        except BtError as exc:
            first = exc.diagnostics[0].message.split(": expected")[0] if exc.diagnostics else "no value"
            diags.append(Diagnostic("E153", f"{option}: not a constant expression ({first})", Span(file=path),
                                    "a value is an integer, true/false, an enum member or a "
                                    "constant expression"))
            continue
        if len(built.consts) != 1 or built.consts[0].name != name or built.tree is not None:
            diags.append(Diagnostic("E153", f"{option}: not a constant name and value", Span(file=path),
                                    "write -D NAME=VALUE"))
            continue
        out[name] = ConstOverride(built.consts[0].expr, option)
    if diags:
        raise BtError(diags)
    return out


def _blame_overrides(diags: list[Diagnostic], overrides: dict) -> list[Diagnostic]:
    """An error the `-D` values cause shows in the file, where the file is fine: say which
    values were set."""
    given = ", ".join(o.option for o in overrides.values())
    out = []
    for d in diags:
        if d.is_error and d.code not in ("E152", "E153"):
            hint = f"{d.hint}; " if d.hint else ""
            d = replace(d, hint=f"{hint}this check used the values set with {given}")
        out.append(d)
    return out


def analyse_source(source: Source, name: str | None = None,
                   constants: Constants = None) -> tuple[Mission | None, list[Diagnostic], str]:
    """Parse and check; returns (mission or None when there are errors, diagnostics, text).
    `constants` replaces the values of the named `const`s (as `-D NAME=VALUE` does)."""
    text = ""
    try:
        text, name = _text_and_name(source, name)
        built = build(text, name)
        overrides = _overrides(constants, name)
    except BtError as exc:
        return None, exc.diagnostics, text
    try:
        mission, diags = analyse(built, overrides)
        if overrides and any(d.is_error for d in diags):
            diags = _blame_overrides(diags, overrides)
    except RecursionError:
        return None, [too_deep(text, name)], text
    if any(d.is_error for d in diags):
        return None, diags, text
    return mission, diags, text


def load(source: Source, name: str | None = None, constants: Constants = None) -> Mission:
    """A checked mission from a `.bt` path or text; raises `BtError` with every error found.

    `constants` gives named `const`s other values ({"LOSS_TICKS": 20}), as `-D` does: one
    file can be verified at the small bounds a model checker likes and flown with field
    values, and the generated code and reports say which values were set."""
    mission, diags, text = analyse_source(source, name, constants)
    if mission is None:
        raise BtError([d for d in diags if d.is_error], text)
    return mission


def check(source: Source, name: str | None = None, constants: Constants = None) -> list[Diagnostic]:
    """Every diagnostic (errors and warnings) for a `.bt` path or text, sorted by position."""
    return analyse_source(source, name, constants)[1]


def format(source: Source, name: str | None = None) -> str:  # noqa: A001 - the API's word
    """Canonical `.bt` text; raises `BtError` if the source does not parse."""
    text, name = _text_and_name(source, name)
    built = build(text, name)
    try:
        return format_mission(built)
    except RecursionError:
        raise BtError([too_deep(text, name)], text) from None


def _mission(source: "Source | Mission", constants: Constants = None) -> Mission:
    """The checked mission of a path, a text or a `Mission`; `constants` only apply when
    loading (a loaded mission's types were computed from its constants' values)."""
    if not isinstance(source, Mission):
        return load(source, constants=constants)
    if constants:
        differ = _other_values(source, constants)
        if differ:
            raise ValueError(f"constants {differ} apply when a mission is loaded: pass the path, "
                             "or load(path, constants=...)")
    return source


def _other_values(m: Mission, constants) -> dict:
    """The `constants` that `m` was not loaded with (unknown names included)."""
    have = m.const_values
    return {k: v for k, v in constants.items()
            if k not in have or value_text(have[k]) != value_text(v)}


def summary(m: Mission) -> dict[str, int]:
    return {
        "nodes": len(m.nodes),
        "variables": len(m.blackboard) + len(m.environment.vars),
        "specs": len(m.specs),
    }


def run(source: "Source | Mission", ticks: int | None = None, seed: int | None = 0,
        inputs: "str | os.PathLike | list | None" = None, strict: bool = False,
        constants: Constants = None):
    """Run a mission in the reference interpreter; returns a `bt_dsl.interp.Trace`.

    Nondeterminism is resolved by `inputs` (an input trace: a path, or its lines) when given,
    else by a random generator seeded with `seed`. With `inputs`, `ticks` defaults to the
    trace's last tick. Raises `BtError` for a mission with errors and
    `bt_dsl.errors.SemanticRuntimeError` (with `.trace`, the run so far) for a run-time fault,
    a deadlock, or an input trace the mission does not allow.
    """
    from bt_dsl import interp

    mission = _mission(source, constants)
    if inputs is not None:
        if isinstance(inputs, (str, os.PathLike)) and not (isinstance(inputs, str) and "\n" in inputs):
            chooser = interp.TraceChooser.from_file(inputs, strict=strict)
        else:
            chooser = interp.TraceChooser(inputs, strict=strict)
        n = chooser.last_tick if ticks is None else ticks
    else:
        chooser = interp.RandomChooser(seed)
        n = 10 if ticks is None else ticks
    return interp.run(mission, n, chooser)


#: engines of `verify`: the bundled checker (`bt_dsl.verify.engine`) and the external ones
BUNDLED_ENGINES = ("bundled", "explicit", "bmc")
EXTERNAL_ENGINES = ("nusmv", "nuxmv")


def emit(source: "Source | Mission", target: str, constants: Constants = None, **extra) -> dict[str, str]:
    """Generated files for `target` (`smv`, `py_trees`, `cpp`, ...): {relative path: text}.

    `extra` holds backend-specific settings (e.g. `observe="all"` for `smv`).
    """
    from bt_dsl.backends import EmitOptions, backend

    mission = _mission(source, constants)
    return backend(target).emit(mission, EmitOptions(source_name=mission.source, extra=dict(extra)))


def verify(source: "Source | Mission", engine: str = "bundled", bound: int | None = None,
           only: "list[str] | None" = None, timeout: float | None = None,
           constants: Constants = None, **kw):
    """Check the mission's specs; returns a `bt_dsl.verify.result.VerifyReport`.

    `engine`: `bundled` (the bundled checker picks per property), `explicit`, `bmc`, or an
    external engine `nusmv` / `nuxmv` run on the emitted SMV (`bound` selects its BMC).
    `only` restricts to the named specs. `progress=callable` hears what is being done
    (`progress("exploring: 120,000 states, depth 85")`; the CLI draws it as a progress
    line). Raises `bt_dsl.verify.external.EngineNotFound` when the engine is not installed.
    """
    mission = _mission(source, constants)
    if engine in EXTERNAL_ENGINES:
        from bt_dsl.verify.external import verify_external

        return verify_external(mission, engine, bound=bound, only=only, timeout=timeout, **kw)
    if engine not in BUNDLED_ENGINES:
        raise ValueError(f"unknown engine '{engine}'; known: {', '.join(BUNDLED_ENGINES + EXTERNAL_ENGINES)}")
    try:
        from bt_dsl.verify import engine as bundled
    except ModuleNotFoundError as exc:
        if exc.name != "bt_dsl.verify.engine":
            raise
        from bt_dsl.verify.external import EngineNotFound

        raise EngineNotFound("the bundled checker (bt_dsl.verify.engine) is not part of this "
                             "build yet; use --engine nusmv") from None
    return bundled.verify(mission, engine=engine, bound=bound, only=only, timeout=timeout, **kw)


# ---------------------------------------------------------------- simulation

#: scenario presets of `simulate` (bt_dsl.sim.world.PRESETS)
SIM_PRESETS = ("nominal", "buried-gaps", "strong-current", "low-battery", "restricted-zone")


def bind(source: "Source | Mission", binding=None, params=None, constants: Constants = None):
    """The mission bound to the simulator: a `bt_dsl.sim.mission.BoundMission` (picklable).

    `binding`: a path to the TOML binding, a `bt_dsl.sim.binding.Binding`, or None for
    `<mission>.sim.toml` next to the `.bt` file. Raises `BtError` (codes S1xx, positioned in
    the binding file) when the binding does not fit the mission.
    """
    from bt_dsl.sim.binding import Binding, binding_constants, default_binding_path, load_binding
    from bt_dsl.sim.mission import BoundMission

    if isinstance(binding, Binding):
        path, flown = None, dict(binding.constants)
    else:
        where = source.source if isinstance(source, Mission) else _text_and_name(source, None)[1]
        path = binding if binding is not None else default_binding_path(where)
        flown = binding_constants(path)
    flown.update(constants or {})  # -D on the command line wins over the binding
    if isinstance(source, Mission):
        mission = source
        known = {k: v for k, v in flown.items() if k in mission.const_values}  # others: S112 in the binding
        differ = [f"{k} = {v}" for k, v in _other_values(mission, known).items()]
        if differ:
            raise BtError([Diagnostic("S112", f"the binding flies the mission with {', '.join(differ)}, but "
                                      "this mission was loaded with other values", Span(file=str(path or "")),
                                      "load it with those constants (bt_dsl.load(path, constants=...)) "
                                      "or pass the .bt path")])
    else:
        mission = load(source, constants=flown)
    b = binding if isinstance(binding, Binding) else load_binding(path, mission)
    return BoundMission.create(mission, b, params)


def sim_scenario(spec, seed: int = 0):
    """A `bt_dsl.sim.world.Scenario` from a preset name, a scenario file (`.toml`/`.json`),
    `ScenarioParams` or a `Scenario`; `seed` draws a preset's scenario."""
    from bt_dsl.sim.world import PRESETS, Scenario, ScenarioParams, generate_scenario, load_scenario

    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, ScenarioParams) or (isinstance(spec, str) and spec in PRESETS):
        return generate_scenario(spec, seed)
    p = Path(spec)
    if not p.is_file():
        raise BtError([Diagnostic("S120", f"no scenario preset or file '{spec}'", Span(file=str(spec)),
                                  f"presets: {', '.join(PRESETS)}; or a .toml / .json scenario file "
                                  "(docs/simulator.md)")])
    try:
        return load_scenario(p)
    except Exception as exc:  # noqa: BLE001 - any problem with the file is an input error
        raise BtError([Diagnostic("S120", f"cannot read scenario {p}: {type(exc).__name__}: {exc}",
                                  Span(file=str(p)), "see 'Scenario files' in docs/simulator.md")]) from None


def _bound(source, binding, params, constants):
    """`source` bound to the simulator (a `BoundMission` is used as it is)."""
    from bt_dsl.sim.mission import BoundMission

    if isinstance(source, BoundMission):
        if binding is not None or params is not None or constants:
            raise ValueError("a BoundMission is already bound: pass binding, params and constants to bind()")
        return source
    return bind(source, binding, params, constants)


def simulate(source: "Source | Mission", scenario="nominal", binding=None, seed: int = 0,
             duration: float | None = None, params=None, baseline: bool = True,
             constants: Constants = None):
    """Run the mission's generated py_trees code on the simulated vehicle once.

    Returns a `bt_dsl.sim.mission.SimulationRun`: `.log` (RunLog, JSON lines), `.metrics`
    (MissionMetrics), `.monitor` (MonitorReport: specs checked on the run, assumptions),
    `.plot(path)`, `.ok`. `scenario`: preset name, scenario file, ScenarioParams or Scenario;
    `seed`: the preset's scenario and the run's noise; `duration`: simulated seconds at
    most; `baseline`: also simulate the lawnmower survey (efficiency metrics).
    """
    from bt_dsl.sim.mission import simulate_mission

    bound = _bound(source, binding, params, constants)
    return simulate_mission(bound, sim_scenario(scenario, seed), seed, duration, baseline)


def simulate_campaign(source: "Source | Mission", scenario="nominal", binding=None,
                      seeds=range(20), jobs: int = 2, executor=None, progress=None,
                      duration: float | None = None, params=None, baseline: bool = True,
                      constants: Constants = None):
    """Monte-Carlo runs of the mission over `seeds` in parallel (`jobs` processes, or any
    `concurrent.futures.Executor`); returns a `bt_dsl.sim.mission.CampaignReport`
    (median and 5-95 % of each metric, failures, monitor verdicts per run).
    `progress(done, total, run_result)` is called as runs finish."""
    import time as _time

    from bt_dsl.sim.mission import CampaignReport, FixedScenario, campaign
    from bt_dsl.sim.world import PRESETS, ScenarioParams

    bound = _bound(source, binding, params, constants)
    if isinstance(scenario, (ScenarioParams,)) or (isinstance(scenario, str) and scenario in PRESETS):
        spec, name = scenario, scenario if isinstance(scenario, str) else "custom"
    else:
        fixed = sim_scenario(scenario)
        spec, name = FixedScenario(fixed), fixed.name
    seeds = list(seeds)
    t0 = _time.perf_counter()
    result = campaign(bound, spec, seeds, executor=executor, jobs=jobs, progress=progress,
                      baseline=baseline, max_time=duration)
    return CampaignReport(result, bound.mission.name, name, tuple(seeds), jobs,
                          _time.perf_counter() - t0, bound.mission.overridden_json())
