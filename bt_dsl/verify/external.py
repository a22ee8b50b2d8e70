"""External engines: NuSMV 2.5 (and nuXmv) on the SMV backend's output.

`verify_external(mission, engine, bound=None, ...)` emits the mission's SMV
(`bt_dsl.backends.smv.translate`), runs the engine once on a command script (BDD mode by
default; with `bound` its BMC: `check_ltlspec_bmc -k K` for LTL and `check_invar_bmc -a
een-sorensson -k K` for invariants), and reads its answers back:

- results are matched by property NAME (each check is preceded by an `echo` marker), and
  timed with the engine's `time` command (CPU seconds per property);
- traces (`-> State: i.j <-`, `-> Input: i.j <-`, `-- Loop starts here`; only changed
  values printed after the first state) are rebuilt into full states, mapped back to `.bt`
  names and turned into an input trace (initial values, sensed environment per tick, leaf
  choices from the IVARs), which is REPLAYED in the interpreter: the replayed states must
  equal NuSMV's, and the replayed run must violate the property (an LTL lasso is evaluated
  with `bt_dsl.verify.lasso`). A counterexample that does not replay is reported with a
  reason starting with `UNCONFIRMED` (a bug in the encoding; the CLI exits with 3);
- `check_fsm` detects a reachable deadlock (the `assume`s exclude every successor); it is
  reported as a `deadlock` result with a path to the deadlock state, and LTL/CTL verdicts
  become `unknown` (NuSMV ignores runs that end in a deadlock);
- BMC "no counterexample up to k" is `unknown` with bound k, never `proved`; CTL in BMC
  mode is `unsupported`. An een-sorensson induction proof of an invariant is `proved`.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from bt_dsl import interp
from bt_dsl.backends import EmitOptions
from bt_dsl.backends.smv import SmvModel, SmvSpec, VarKind, translate
from bt_dsl.interp import CallbackChooser, PointKind, StateFrame
from bt_dsl.model import Mission, Status
from bt_dsl.verify.lasso import violates
from bt_dsl.verify.result import Counterexample, PropertyResult, Verdict, VerifyReport

#: engine name -> (executable, environment variable that may give its path)
ENGINES = {"nusmv": ("NuSMV", "BT_DSL_NUSMV"), "nuxmv": ("nuXmv", "BT_DSL_NUXMV")}

#: reasons of counterexamples that the interpreter did not confirm start with this
UNCONFIRMED = "UNCONFIRMED"


class EngineNotFound(Exception):
    """The external engine is not installed (or not where its variable says)."""


class EngineFailed(Exception):
    """The engine rejected the emitted model or crashed: a bug in bt-compile."""


def find_engine(engine: str) -> str:
    """The path of `engine`'s executable, or `EngineNotFound` saying how to get it."""
    if engine not in ENGINES:
        raise EngineNotFound(f"unknown external engine '{engine}' (known: {', '.join(ENGINES)})")
    exe, var = ENGINES[engine]
    given = os.environ.get(var)
    if given:
        if os.access(given, os.X_OK):
            return given
        raise EngineNotFound(f"{var}={given} is not an executable")
    for cand in (shutil.which(exe), str(Path.home() / ".local" / "bin" / exe)):
        if cand and os.access(cand, os.X_OK):
            return cand
    hint = ("install it with scripts/install-nusmv.sh (builds NuSMV 2.5.4 into ~/.local/bin)"
            if engine == "nusmv" else "nuXmv is not redistributable: download it from nuxmv.fbk.eu")
    raise EngineNotFound(f"{exe} not found on PATH or in ~/.local/bin ({var} may give its path); {hint}")


# ---- reading NuSMV's output ------------------------------------------------------------

@dataclass
class RawTrace:
    """A trace as NuSMV printed it, with every state and input completed."""

    states: list[dict[str, str]] = field(default_factory=list)
    #: inputs[k] led into states[k] (inputs[0] is empty)
    inputs: list[dict[str, str]] = field(default_factory=list)
    #: indices of states preceded by `-- Loop starts here`
    loop_marks: list[int] = field(default_factory=list)


_STATE = re.compile(r"^->\s*State:\s*(\d+)\.(\d+)\s*<-")
_INPUT = re.compile(r"^->\s*Input:\s*(\d+)\.(\d+)\s*<-")
_ASSIGN = re.compile(r"^\s+([A-Za-z_][A-Za-z0-9_$#\.\[\]]*)\s*=\s*(.*?)\s*$")


def parse_trace(lines: list[str]) -> RawTrace | None:
    """The trace in `lines` (after "as demonstrated by ..."), or None if there is none."""
    t = RawTrace()
    cur: dict[str, str] | None = None
    pending_input: dict[str, str] = {}
    last_input: dict[str, str] = {}
    loop_next = False
    for line in lines:
        if _STATE.match(line):
            cur = dict(t.states[-1]) if t.states else {}
            t.inputs.append(dict(pending_input) if t.states else {})
            t.states.append(cur)
            if loop_next:
                t.loop_marks.append(len(t.states) - 1)
                loop_next = False
            continue
        if _INPUT.match(line):
            pending_input = dict(last_input)
            cur = pending_input
            continue
        if line.strip().startswith("-- Loop starts here"):
            loop_next = True
            continue
        m = _ASSIGN.match(line)
        if m and cur is not None:
            cur[m.group(1)] = m.group(2)
            if cur is pending_input:
                last_input = pending_input
            continue
        if line.startswith("--") or line.startswith("@@") or line.startswith("elapse"):
            if t.states:
                break
    # the values printed into `pending_input` after a state belong to that state's input
    return t if t.states else None


@dataclass
class Block:
    """What the engine printed for one property."""

    name: str
    lines: list[str]
    seconds: float = 0.0


_ELAPSE = re.compile(r"^elapse:\s*(-?[0-9.]+)\s*seconds")
_REACH = re.compile(r"reachable states:\s*([0-9.e+]+)")


def split_output(stdout: str) -> tuple[dict[str, Block], list[str], float]:
    """Blocks by property name (from `@@PROP name` markers), the `@@FSM` block, build time."""
    blocks: dict[str, Block] = {}
    fsm: list[str] = []
    cur: list[str] | None = None
    current: Block | None = None
    build = 0.0
    mode = ""
    for line in stdout.splitlines():
        if line.startswith("@@PROP "):
            current = Block(line[len("@@PROP "):].strip(), [])
            blocks[current.name] = current
            cur, mode = current.lines, "prop"
            continue
        if line.startswith("@@FSM"):
            cur, mode, current = fsm, "fsm", None
            continue
        if line.startswith("@@BUILT"):
            mode = "built"
            continue
        m = _ELAPSE.match(line)
        if m:
            secs = max(0.0, float(m.group(1)))
            if mode == "prop" and current is not None:
                current.seconds = secs
            elif mode == "built":
                build = secs
            elif mode == "fsm":
                build += secs
            mode = ""
            continue
        if cur is not None:
            cur.append(line)
    return blocks, fsm, build


_RESULT = re.compile(r"^-- (?:specification|invariant)\b.*?\bis (true|false)[ \t]*$", re.S | re.M)
_BOUNDED = re.compile(r"^-- no (?:proof or )?counterexample found with bound (\d+)", re.M)


def _verdict(block: Block) -> tuple[str, int | None]:
    """('true' | 'false' | 'bounded' | 'none', last bound). The engine re-prints the formula,
    over several lines when it contains a `case`; the verdict ends it."""
    head = "\n".join(_before_trace(block.lines))
    found = _RESULT.search(head)
    bounds = [int(b) for b in _BOUNDED.findall(head)]
    bound = bounds[-1] if bounds else None
    if found:
        return found.group(1), bound
    return ("bounded" if bounds else "none"), bound


def _before_trace(lines: list[str]) -> list[str]:
    for k, line in enumerate(lines):
        if "as demonstrated by the following execution sequence" in line:
            return lines[:k]
    return lines


def _deadlock_state(fsm: list[str]) -> dict[str, str] | None:
    for k, line in enumerate(fsm):
        if line.startswith("A deadlock state is"):
            out = {}
            for l2 in fsm[k + 1:]:
                m = re.match(r"^\s*([A-Za-z_][A-Za-z0-9_$#]*)\s*=\s*(.*?)\s*$", l2)
                if not m:
                    break
                out[m.group(1)] = m.group(2)
            return out
    return None


def _reachable(fsm: list[str]) -> int | None:
    for line in fsm:
        m = _REACH.search(line)
        if m:
            return int(float(m.group(1)))
    return None


# ---- running the engine ---------------------------------------------------------------

@dataclass
class Run:
    stdout: str
    stderr: str
    seconds: float
    timed_out: bool = False


def run_engine(exe: str, smv_text: str, script: str, timeout: float | None = None,
               memory_mb: int | None = None, workdir: str | None = None,
               order: str | None = None) -> Run:
    """Run `exe [-i model.ord] -source script model.smv` (stdin closed, as NuSMV needs) in a
    temp dir; `order` is the text of a BDD variable order file."""
    with tempfile.TemporaryDirectory(prefix="bt-smv-", dir=workdir) as d:
        model = Path(d) / "model.smv"
        cmds = Path(d) / "commands.txt"
        model.write_text(smv_text, encoding="utf-8")
        cmds.write_text(script, encoding="utf-8")
        args = [exe]
        if order:
            (Path(d) / "model.ord").write_text(order, encoding="utf-8")
            args += ["-i", "model.ord"]
        preexec = None
        if memory_mb:
            def preexec():  # pragma: no cover - runs in the child
                import resource

                limit = memory_mb * 1024 * 1024
                resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        t0 = time.monotonic()
        try:
            p = subprocess.run([*args, "-source", str(cmds), str(model)], cwd=d, stdin=subprocess.DEVNULL,
                               capture_output=True, text=True, timeout=timeout, preexec_fn=preexec)
        except subprocess.TimeoutExpired as exc:
            out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
            err = exc.stderr.decode() if isinstance(exc.stderr, bytes) else (exc.stderr or "")
            return Run(out, err, time.monotonic() - t0, timed_out=True)
        secs = time.monotonic() - t0
        if p.returncode != 0 or re.search(r"^file .*: line \d+:", p.stdout + p.stderr, re.M):
            if memory_mb and ("memory" in (p.stdout + p.stderr).lower() or p.returncode < 0):
                return Run(p.stdout, p.stderr + "\nmemory limit", secs, timed_out=True)
            msg = "\n".join(x for x in (p.stderr + p.stdout).splitlines()
                            if x.strip() and not x.startswith("***"))[-2000:]
            raise EngineFailed(f"{Path(exe).name} rejected the emitted model (exit {p.returncode}):\n{msg}")
        return Run(p.stdout, p.stderr, secs)


def bdd_script(specs: list[SmvSpec]) -> str:
    lines = ["set traces_show_defines 0", "go", "echo @@BUILT", "time", "echo @@FSM", "check_fsm",
             "print_reachable_states", "time"]
    for s in specs:
        cmd = {"invariant": "check_invar", "ltl": "check_ltlspec", "ctl": "check_ctlspec"}[s.kind]
        lines += [f"echo @@PROP {s.smv}", f"{cmd} -P {s.smv}", "time"]
    return "\n".join([*lines, "quit", ""])


def bmc_script(specs: list[SmvSpec], bound: int) -> str:
    lines = ["set traces_show_defines 0", "go_bmc", "echo @@BUILT", "time"]
    for s in specs:
        if s.kind == "invariant":
            cmd = f"check_invar_bmc -a een-sorensson -k {bound} -P {s.smv}"
        elif s.kind == "ltl":
            cmd = f"check_ltlspec_bmc -k {bound} -P {s.smv}"
        else:
            continue
        lines += [f"echo @@PROP {s.smv}", cmd, "time"]
    return "\n".join([*lines, "quit", ""])


# ---- mapping traces back and replaying them -------------------------------------------

def _json(v: Any) -> Any:
    return v.value if isinstance(v, Status) else v


class Mapper:
    """Turns NuSMV states into interpreter inputs and compares the replayed states."""

    def __init__(self, m: Mission, model: SmvModel):
        self.m = m
        self.model = model
        self.lay = interp.layout(m)
        self.modes = dict(model.py_trees_memory)
        self.parent = {c: n.index for n in self.lay.nodes for c in n.children}
        self.choice_var: dict[tuple[str, str], Any] = {}
        for v in model.variables:
            if v.kind is VarKind.CHOICE:
                self.choice_var[(v.name, v.label)] = v

    def decode(self, raw: dict[str, str]) -> dict[str, Any]:
        out = {}
        for k, text in raw.items():
            v = self.model.var(k)
            if v is not None:
                out[k] = v.value(text)
        return out

    def chooser(self, states: list[dict[str, Any]], inputs: list[dict[str, Any]]) -> CallbackChooser:
        model = self.model
        env_vars = [v for v in model.variables if v.kind is VarKind.ENVIRONMENT]
        fault_var = next((v.smv for v in model.variables if v.kind is VarKind.FAULT), None)
        init_vars = [v for v in model.variables if v.kind in (VarKind.BLACKBOARD, VarKind.ENVIRONMENT,
                                                              VarKind.LOCAL)]

        def fn(point):
            if point.kind is PointKind.INIT:
                keys = set(point.options.keys)
                return {v.name: _json(states[0][v.smv]) for v in init_vars
                        if v.name in keys and v.smv in states[0]}
            k = point.tick
            if point.kind is PointKind.ENV:
                d = {v.name: _json(states[k][v.smv]) for v in env_vars if v.smv in states[k]}
                if fault_var and states[k].get(fault_var) is True and point.options.resolve(d)[0] != "ok":
                    # the update block faulted: NuSMV kept the old value of the variable it could
                    # not assign; the interpreter wants the outcome at the fault, free inputs as given
                    free = {self.lay.env_vars[i].name for i in self.lay.free_env}
                    for env, _f in point.options.faults():
                        e = point.options.as_dict(env)
                        if all(e[x] == d.get(x) for x in free):
                            return e
                return d
            cv = self.choice_var.get((point.node, point.label))
            opts = tuple(point.options)
            if cv is None or cv.smv not in inputs[k]:
                return opts[0]
            iv = inputs[k][cv.smv]
            for o in opts:
                if type(o) is type(iv) and o == iv:
                    return o
            return opts[0]

        return CallbackChooser(fn)

    def seen(self, s) -> dict[str, Any]:
        """Interpreter state `s` as the SMV holds it: {SMV variable: value} (state variables
        whose value the interpreter knows; `started` and `rt_err` are not among them)."""
        lay = self.lay
        out: dict[str, Any] = {}
        for v in self.model.variables:
            if v.kind is VarKind.BLACKBOARD:
                got = s.blackboard[lay.bb_index[v.name]]
            elif v.kind is VarKind.ENVIRONMENT:
                got = s.env[lay.env_index[v.name]]
            elif v.kind is VarKind.LOCAL:
                leaf, _, name = v.name.rpartition(".")
                got = s.locals[lay.local_index[(leaf, name)]]
            elif v.kind is VarKind.STATUS:
                got = s.observed[lay.index[v.name]]
            elif v.kind is VarKind.PT_STATUS:
                i = lay.index[v.name]
                got = s.status[i]
                if self.modes.get(v.name) == "parallel" and s.status[self.parent[i]] is not Status.RUNNING:
                    got = Status.INVALID  # kept only while the synchronised parent runs
            elif v.kind is VarKind.PT_RUNNING:
                got = s.status[lay.index[v.name]] is Status.RUNNING
            elif v.kind in (VarKind.CHILD, VarKind.COUNTER, VarKind.FINAL):
                got = s.memory[lay.index[v.name]]
                if v.kind is VarKind.CHILD and got is None:
                    got = -1
                if v.kind is VarKind.FINAL and got is None:
                    got = Status.INVALID
            else:
                continue
            out[v.smv] = got
        return out

    def mismatch(self, k: int, smv: dict[str, Any], s) -> str | None:
        """The first difference between NuSMV's state k and the interpreter's, or None."""
        for name, got in self.seen(s).items():
            if name not in smv:
                continue
            want = smv[name]
            if not (type(got) is type(want) and got == want):
                v = self.model.var(name)
                return (f"state {k}: {v.kind.value} {v.name or v.smv} is {_show(want)} in the "
                        f"engine's trace but {_show(got)} in the interpreter")
        return None


def _show(v: Any) -> str:
    if isinstance(v, Status):
        return v.value
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


@dataclass
class Replayed:
    cex: Counterexample | None
    problem: str = ""  # why the counterexample is not confirmed ("" when it is)


def replay_counterexample(m: Mission, model: SmvModel, mapper: Mapper, spec: SmvSpec,
                          raw: RawTrace, deadlock: bool = False) -> Replayed:
    """Replay NuSMV's trace in the interpreter and check that it violates `spec`.

    A lasso ends with a repetition of a state of its loop, and NuSMV marks every earlier
    state equal to that last one with `-- Loop starts here`; each mark gives a lasso (the
    run up to the last state, back to the mark), but only the loop NuSMV found is sure to
    violate the formula and be fair, so the marks are tried from the last one back."""
    from bt_dsl.model.evaluate import evaluate

    states = [mapper.decode(s) for s in raw.states]
    inputs = [mapper.decode(i) for i in raw.inputs]
    n = len(states) - 1
    fault_var = next((v.smv for v in model.variables if v.kind is VarKind.FAULT), None)
    faulted = bool(fault_var and states[n].get(fault_var) is True)
    marks = [j for j in raw.loop_marks if j < n and _same(states[j], states[n], model)]
    chooser = mapper.chooser(states, inputs)
    trace = None
    problem = ""
    fault = None
    try:
        trace = interp.run(m, n, chooser)
    except interp.InterpError as exc:
        trace, fault = exc.trace, exc.fault
    except (interp.ChoiceError, interp.DeadlockError) as exc:
        trace = getattr(exc, "trace", None)
        problem = f"the interpreter refused the engine's trace: {exc}"
    if trace is None:
        return Replayed(None, problem or "no replay")
    # tick by tick, the replayed states must be the engine's
    for k in range(len(trace.states)):
        if faulted and k == n:
            break
        bad = mapper.mismatch(k, states[k], trace.states[k])
        if bad:
            problem = problem or bad
            break
    if not problem and faulted != (fault is not None):
        problem = ("the engine's trace ends in a fault the interpreter does not raise" if faulted
                   else f"the interpreter faults where the engine does not: {fault.message}")
    obs = trace.observations()
    ins = trace.inputs()
    candidates: list[int | None] = [None]
    if marks and not faulted and not problem:
        # drop the repeated last state; its input closes the loop
        obs, ins = obs[:n], (ins[:-1] if len(ins) > n else ins)
        # the interpreter's states n and j have the same future when the SMV sees them alike
        candidates = [j for j in reversed(marks)
                      if len(trace.states) == n + 1 and mapper.seen(trace.states[n]) == mapper.seen(trace.states[j])]
        if not candidates:
            problem = "the interpreter's run does not close the engine's loop"
            candidates = [marks[-1]]
    elif raw.loop_marks and not faulted:
        candidates = [raw.loop_marks[-1]]
    frames = [StateFrame(m, s) for s in trace.states[: len(obs)]]

    def cex(loop_start):
        return Counterexample(tuple(obs), loop_start, tuple(ins))

    if problem:
        return Replayed(cex(candidates[0]), problem)
    # the replayed run must violate the property
    if deadlock:
        if interp.successors(m, trace.states[-1], tick=len(trace.states)):
            return Replayed(cex(None), "the interpreter finds successors of the engine's deadlock state")
        return Replayed(cex(None))
    if spec.builtin:
        return Replayed(cex(None), "" if fault is not None else "the replayed run does not fault")
    formula = _formula(m, spec)
    if spec.kind == "invariant":
        last = len(frames) - 1
        if last == 0 and not spec.initially:
            return Replayed(cex(None), "the engine's counterexample is the initial state")
        if evaluate(formula, frames[last]):
            return Replayed(cex(None), f"the invariant holds in the replayed state {last}")
        return Replayed(cex(None))
    if spec.kind == "ltl":
        why = "the replayed run satisfies the formula"
        for j in candidates:
            if not violates(formula, frames, j):
                continue
            unfair = [f.name for f in m.environment.fairs
                      if j is not None and not any(evaluate(f.expr, fr) for fr in frames[j:])]
            if unfair:
                why = f"the loop of the replayed run is not fair ('{unfair[0]}')"
                continue
            return Replayed(cex(j))
        return Replayed(cex(candidates[0]), why)
    return Replayed(cex(candidates[0]))  # CTL: the witness replays; its branching is not re-checked


def _formula(m: Mission, spec: SmvSpec):
    for s in m.specs:
        if s.name == spec.name:
            return s.formula
    raise KeyError(spec.name)


def _same(a: dict, b: dict, model: SmvModel) -> bool:
    keys = [v.smv for v in model.variables if v.kind not in (VarKind.CHOICE, VarKind.ENV_CHOICE)]
    return all(a.get(k) == b.get(k) for k in keys)


# ---- the whole check --------------------------------------------------------------------

def verify_external(mission: Mission, engine: str = "nusmv", bound: int | None = None,
                    only: list[str] | None = None, timeout: float | None = None,
                    memory_mb: int | None = None, options: EmitOptions | None = None,
                    progress=None) -> VerifyReport:
    """Check every spec of `mission` (and `range_ok`, and deadlocks in BDD mode) with an
    external engine; see the module docstring. `only` restricts to the named specs."""
    exe = find_engine(engine)
    model = translate(mission, options)
    specs = [s for s in model.specs if only is None or s.name in only]
    if only is not None:
        unknown = sorted(set(only) - {s.name for s in model.specs})
        if unknown:
            raise KeyError(f"no spec named {', '.join(repr(u) for u in unknown)}; "
                           f"specs: {', '.join(s.name for s in model.specs)}")
    method = f"{engine}-{'bmc' if bound is not None else 'bdd'}"
    script = bmc_script(specs, bound) if bound is not None else bdd_script(specs)
    if progress is not None:
        progress(f"{engine} on {len(specs)} properties")
    run = run_engine(exe, model.text, script, timeout, memory_mb,
                     order=model.order_text if bound is None else None)
    if progress is not None:
        progress(f"{engine} done; replaying its counterexamples in the interpreter")
    blocks, fsm, _ = split_output(run.stdout)
    mapper = Mapper(mission, model)
    results: list[PropertyResult] = []
    reach = _reachable(fsm) if bound is None else None
    deadlocked = False
    if bound is None and not run.timed_out:
        dl = _deadlock_result(mission, model, mapper, exe, fsm, reach, method, timeout, memory_mb)
        if dl is not None:
            results.append(dl)
            deadlocked = True
    for s in specs:
        results.append(_result(mission, model, mapper, s, blocks.get(s.smv), bound, method, run,
                               reach, deadlocked))
    return VerifyReport(mission.name, engine, tuple(results))


def _result(m, model, mapper, s: SmvSpec, block: Block | None, bound, method, run: Run, reach,
            deadlocked: bool) -> PropertyResult:
    base = PropertyResult(s.name, s.kind, Verdict.UNKNOWN, method, bound, 0.0, None, s.source,
                          states=reach)
    if bound is not None and s.kind == "ctl":
        return replace(base, verdict=Verdict.UNSUPPORTED,
                       reason="NuSMV's BMC does not check CTL; run without --bound (BDD mode)")
    if block is None:
        why = "time limit" if run.timed_out and "memory" not in run.stderr else (
            "memory limit" if run.timed_out else "the engine printed no answer")
        return replace(base, reason=why)
    base = replace(base, time_s=block.seconds)
    verdict, reached = _verdict(block)
    if deadlocked and s.kind in ("ltl", "ctl"):
        said = {"true": "true", "false": "false"}.get(verdict, "nothing")
        return replace(base, reason=f"a reachable deadlock: NuSMV ignores the runs that end in it, "
                                    f"so its answer ({said}) does not cover them")
    if verdict == "true":
        return replace(base, verdict=Verdict.PROVED,
                       reason="een-sorensson induction" if bound is not None else "")
    if verdict == "bounded" or (verdict == "none" and reached is not None):
        return replace(base, bound=reached, reason=f"no counterexample up to bound {reached} (BMC)")
    if verdict == "none":
        return replace(base, reason="time limit" if run.timed_out else "the engine printed no verdict")
    raw = parse_trace(_after_demonstrated(block.lines))
    if raw is None:
        return replace(base, verdict=Verdict.VIOLATED, reason="the engine printed no counterexample")
    rep = replay_counterexample(m, model, mapper, s, raw)
    reason = f"{UNCONFIRMED}: {rep.problem}" if rep.problem else ""
    k = len(rep.cex.ticks) - 1 if rep.cex else bound
    return replace(base, verdict=Verdict.VIOLATED, counterexample=rep.cex, reason=reason, bound=k)


def _after_demonstrated(lines: list[str]) -> list[str]:
    for k, line in enumerate(lines):
        if "as demonstrated by the following execution sequence" in line:
            return lines[k + 1:]
    return lines


def _deadlock_result(m, model: SmvModel, mapper: Mapper, exe: str, fsm: list[str], reach, method,
                     timeout, memory_mb) -> PropertyResult | None:
    src = f"{m.source}:1"
    if reach == 0:
        return PropertyResult("deadlock", "deadlock", Verdict.VIOLATED, method, 0, 0.0, None, src,
                              "no initial state satisfies the assumes", states=0)
    state = _deadlock_state(fsm)
    if state is None:
        return None
    conds = []
    for k, v in state.items():
        var = model.var(k)
        if var is not None and var.kind not in (VarKind.CHOICE, VarKind.ENV_CHOICE):
            conds.append(f"({k} = {v})")
    probe = "deadlock_probe"
    while re.search(rf"\b{probe}\b", model.text):
        probe += "_"
    text = model.text + f"\n-- the deadlock state check_fsm found\nINVARSPEC NAME {probe} := !({' & '.join(conds)});\n"
    script = "\n".join(["set traces_show_defines 0", "go", f"echo @@PROP {probe}",
                        f"check_invar -P {probe}", "time", "quit", ""])
    run = run_engine(exe, text, script, timeout, memory_mb, order=model.order_text)
    blocks, _, _ = split_output(run.stdout)
    block = blocks.get(probe)
    cex, reason = None, "the assumes exclude every environment value from this state"
    if block is not None:
        raw = parse_trace(_after_demonstrated(block.lines))
        if raw is not None:
            spec = SmvSpec("deadlock", "invariant", probe, src, True, True)
            rep = replay_counterexample(m, model, mapper, spec, raw, deadlock=True)
            cex = rep.cex
            if rep.problem:
                reason = f"{UNCONFIRMED}: {rep.problem}"
    k = len(cex.ticks) - 1 if cex else None
    return PropertyResult("deadlock", "deadlock", Verdict.VIOLATED, method, k,
                          block.seconds if block else 0.0, cex, src, reason, states=reach)
