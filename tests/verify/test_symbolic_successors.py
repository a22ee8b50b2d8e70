"""The symbolic transition relation has exactly the interpreter's one-step semantics.

From every state the interpreter reaches (up to a cap), the current copy of the encoding
is pinned to that state and every next state `trans` allows is enumerated with the
solver: the set must equal `bt_dsl.interp.successors` (next states), the faults possible
in that step must be the interpreter's error successors (kind, node, variable, value),
and the initial states must be `initial_states`; the domain constraints induction starts
from must hold initially and after every tick. Both encodings (integers, bit-vectors),
on the examples and on random missions of the shared strategy (with range overflows).
`SYMBOLIC_EXAMPLES=<n>` raises the number of random missions.
"""

from __future__ import annotations

import os
from collections import deque
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bt_dsl
from bt_dsl.interp import initial_states, successors
from bt_dsl.verify.symbolic import Encoding, Observe, SymbolicMission
from bt_dsl.verify.symbolic.encode import domain_is_invariant
from bt_dsl.verify.symbolic.values import SORT_NUM

from strategies import missions

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.bt"))
CAP = 30
RANDOM = int(os.environ.get("SYMBOLIC_EXAMPLES", "25"))


def _all_models(sm: SymbolicMission, facts, terms, limit: int = 20_000) -> set[tuple]:
    """Every assignment of `terms` (raw values) consistent with `facts`."""
    c = sm.c
    solver = sm.env.factory.Solver(name="z3")
    for f in facts:
        solver.add_assertion(f)
    out: set[tuple] = set()
    while solver.solve():
        vals = [solver.get_value(t) for t in terms]
        out.add(tuple(v.constant_value() for v in vals))
        solver.add_assertion(c.not_(c.and_(*(c.eq(t, v) for t, v in zip(terms, vals)))))
        assert len(out) < limit, "too many models"
    return out


def symbolic_successors(sm: SymbolicMission, s) -> set:
    nxt = [sv.nxt for sv in sm.state_vars]
    out = set()
    for vals in _all_models(sm, [sm.encode_state(s), sm.trans], nxt):
        raw = {sv.name: sm.c.raw_value(_raw(v), sv.sort) for sv, v in zip(sm.state_vars, vals)}
        out.add(sm.decode_state(raw))
    return out


def _raw(v):
    return v if isinstance(v, bool) else int(v)


def symbolic_faults(sm: SymbolicMission, s) -> set:
    out = set()
    for fp in sm.faults:
        facts = [sm.encode_state(s), sm.input_ok, fp.cond]
        if fp.value is None:
            if _all_models(sm, facts, [], limit=2):
                out.add((fp.kind, fp.node, fp.variable, None))
            continue
        for (v,) in _all_models(sm, facts, [fp.value]):
            out.add((fp.kind, fp.node, fp.variable, sm.c.raw_value(_raw(v), SORT_NUM)))
    return out


def symbolic_initial(sm: SymbolicMission) -> set:
    cur = [sv.cur for sv in sm.state_vars]
    out = set()
    for vals in _all_models(sm, [sm.init], cur):
        raw = {sv.name: sm.c.raw_value(_raw(v), sv.sort) for sv, v in zip(sm.state_vars, vals)}
        out.add(sm.decode_state(raw))
    return out


def compare(source: str, encoding: Encoding, cap: int = CAP) -> None:
    m = bt_dsl.load(source)
    sm = SymbolicMission(m, encoding, Observe.ALL)
    assert domain_is_invariant(sm), f"the domain constraints are not invariant ({encoding.value})\n{source}"
    init = initial_states(m)
    got_init = symbolic_initial(sm)
    assert got_init == set(init), (f"initial states differ ({encoding.value})\nonly interpreter: "
                                   f"{set(init) - got_init}\nonly symbolic: {got_init - set(init)}\n{source}")
    queue, seen = deque(init), set(init)
    while queue and len(seen) < cap:
        s = queue.popleft()
        succ = successors(m, s)
        want = {x.state for x in succ if x.state is not None}
        got = symbolic_successors(sm, s)
        if want != got:
            pytest.fail(f"successors differ ({encoding.value}) from\n  {s}\nonly interpreter:\n  "
                        + "\n  ".join(map(str, want - got)) + "\nonly symbolic:\n  "
                        + "\n  ".join(map(str, got - want)) + f"\n{source}")
        want_f = {(x.error.kind, x.error.node, x.error.variable, x.error.value) for x in succ if x.state is None}
        got_f = symbolic_faults(sm, s)
        assert want_f == got_f, (f"faults differ ({encoding.value}) from {s}\ninterpreter: {want_f}\n"
                                 f"symbolic: {got_f}\n{source}")
        for t in want:
            if t not in seen:
                seen.add(t)
                queue.append(t)


@pytest.mark.parametrize("encoding", list(Encoding), ids=lambda e: e.value)
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_symbolic_successors_equal_the_interpreters_on_the_examples(path, encoding):
    compare(path.read_text(encoding="utf-8"), encoding, cap=20)


@settings(max_examples=RANDOM, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(missions(max_nodes=8, allow_overflow=True), st.sampled_from(list(Encoding)))
def test_symbolic_successors_equal_the_interpreters_on_random_missions(source, encoding):
    compare(source, encoding)


FAULTS = """
mission faults
environment {
  go: bool
  bump: bool
  pick: bool
  n: int 0..1 = 0
  update { if bump { n := n + 1 } }
}
blackboard {
  x: int 0..2 = 0
  d: int 0..2 = 2
  q: int 0..2 = 0
}
action Step reads go writes x, d {
  if go { x := x + 1 } else { d := d - 1 }
  return success
}
action Divide reads x, d writes q {
  if x == 2 { q := 2 div d }
  return success
}
action Pick reads pick, x, d writes q {
  if pick { q := x..d }
  return success
}
tree sequence(reactive) root { Step Divide Pick }
"""


@pytest.mark.parametrize("encoding", list(Encoding), ids=lambda e: e.value)
def test_every_kind_of_fault_is_an_error_step_of_the_interpreter(encoding):
    # the environment update overflows n, Step overflows x and d, Divide divides by zero,
    # Pick chooses from an empty range
    compare(FAULTS, encoding, cap=100)
