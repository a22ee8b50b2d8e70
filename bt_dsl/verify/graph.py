"""The reachable state graph of a transition system, explored breadth first.

States are numbered in discovery order, which is BFS order: every state's `depth` is its
distance from an initial state, and following `parent` pointers from a state gives a
shortest path to it. Edges are deduplicated targets; the inputs that select an edge are
not stored (they are recomputed along a counterexample only, which keeps big graphs small).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

from bt_dsl.verify.ts import Input, State, StepError, TransitionSystem


@dataclass(frozen=True)
class ErrorStep:
    """The first (shallowest) failing step found for one error key."""

    source: int
    input: Input
    error: StepError


@dataclass
class StateGraph:
    states: list[State] = field(default_factory=list)
    index: dict[State, int] = field(default_factory=dict)
    #: successors of each explored state (states beyond `explored` have none recorded)
    succ: list[tuple[int, ...]] = field(default_factory=list)
    initial: list[int] = field(default_factory=list)
    initial_inputs: dict[int, Input] = field(default_factory=dict)
    parent: list[int] = field(default_factory=list)
    #: the input of the step parent -> state (BFS tree edges), as the system gave it
    parent_input: list[Input] = field(default_factory=list)
    depth: list[int] = field(default_factory=list)
    errors: dict[str, ErrorStep] = field(default_factory=dict)
    #: states with at least one failing step out of them
    error_sources: set[int] = field(default_factory=set)
    complete: bool = True
    #: why exploration stopped early ("" when complete)
    stopped: str = ""
    seconds: float = 0.0

    @property
    def explored(self) -> int:
        return len(self.succ)

    @property
    def size(self) -> int:
        return len(self.states)

    @property
    def complete_depth(self) -> int:
        """Every path of at most this many steps from an initial state is in the graph: the
        first unexpanded state has depth d, so every state on such a path is expanded."""
        if self.complete or len(self.succ) >= len(self.states):
            return max(self.depth, default=0)
        return self.depth[len(self.succ)]

    @cached_property
    def pred(self) -> list[list[int]]:
        preds: list[list[int]] = [[] for _ in self.states]
        for s, targets in enumerate(self.succ):
            for t in targets:
                preds[t].append(s)
        return preds

    def path_to(self, i: int) -> list[int]:
        path = [i]
        while self.parent[path[-1]] >= 0:
            path.append(self.parent[path[-1]])
        path.reverse()
        return path


def explore(
    ts: TransitionSystem,
    max_states: int | None = None,
    deadline: float | None = None,
    max_depth: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> StateGraph:
    """The reachable graph of `ts`; stops early (``complete=False``) past `max_states`
    states, the `deadline` (a `time.monotonic()` value), or before expanding a state
    `max_depth` steps deep (then every path of up to `max_depth` steps is in the graph).
    `progress(text)` hears how far the exploration is, every few thousand states."""
    start = time.monotonic()
    g = StateGraph()
    states, index, succ, parent, depth = g.states, g.index, g.succ, g.parent, g.depth
    parent_input = g.parent_input

    def add(state: State, par: int, dep: int, inp: Input) -> int:
        i = len(states)
        states.append(state)
        index[state] = i
        parent.append(par)
        parent_input.append(inp)
        depth.append(dep)
        return i

    for inp, s in ts.initial_states():
        if s not in index:
            i = add(s, -1, 0, inp)
            g.initial.append(i)
            g.initial_inputs[i] = inp
    head = 0
    while head < len(states):
        if deadline is not None and time.monotonic() > deadline:
            g.complete, g.stopped = False, "time limit"
            break
        if max_states is not None and len(states) > max_states:
            g.complete, g.stopped = False, f"more than {max_states} states"
            break
        if progress is not None and (head & 4095) == 0:
            progress(f"exploring: {len(states):,} states, depth {depth[head]}")
        if max_depth is not None and depth[head] >= max_depth:
            g.complete, g.stopped = False, f"bound {max_depth}"
            break
        targets: list[int] = []
        d = depth[head] + 1
        for inp, t in ts.successors(states[head]):
            if isinstance(t, StepError):
                g.error_sources.add(head)
                if t.key not in g.errors:
                    g.errors[t.key] = ErrorStep(head, inp, t)
                continue
            j = index.get(t)
            if j is None:
                j = add(t, head, d, inp)
            targets.append(j)
        succ.append(tuple(sorted(set(targets))))
        head += 1
    g.seconds = time.monotonic() - start
    return g


def input_for_edge(ts: TransitionSystem, g: StateGraph, src: int, dst: int) -> Any:
    """An input that takes state `src` to state `dst` (the BFS tree's, else the first one
    `ts` lists), rendered by `ts.render_input(state, input)` when the system has one."""
    raw = _NO_INPUT
    if dst < len(g.parent) and g.parent[dst] == src:
        raw = g.parent_input[dst]
    else:
        target = g.states[dst]
        for inp, t in ts.successors(g.states[src]):
            if not isinstance(t, StepError) and t == target:
                raw = inp
                break
    if raw is _NO_INPUT:
        raise LookupError(f"no step from state {src} to state {dst}")
    render = getattr(ts, "render_input", None)
    return render(g.states[src], raw) if render is not None else raw


_NO_INPUT = object()
