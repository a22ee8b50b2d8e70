"""A spec's atoms, and their values along a counterexample (for the counterexample table).

An *atom* is a maximal non-temporal boolean sub-formula of a spec: what is left when the
boolean connectives (`and or not -> <->`, `if-then-else` on booleans) and the temporal
operators (LTL `G F X U R W`, CTL `AG EF ...`) are peeled off. A comparison is one atom
(`vv < TOP` is not split); an atom that reads no variable and no node (`true`, a boolean
constant) is left out, since its row would never change.

- `spec_atoms(spec)` the atoms in order of first appearance, without repeats;
- `atom_text(atom)` the atom as `.bt` source text;
- `mentions(spec)` the variables and node paths the formula reads;
- `atom_values(m, spec, cex)` each atom's value in each state of the counterexample,
  computed by replaying its inputs in the reference interpreter (as
  `bt_dsl.verify.replay.confirm` does), or None when the replay does not reproduce the
  counterexample's states;
- `faulting_variable(m, cex)` for a `range_ok` counterexample, the variable whose
  assignment faults in the tick after the last state.

Reads only the model and the interpreter.
"""

from __future__ import annotations

from dataclasses import dataclass

from bt_dsl.interp import InterpError, StateFrame, TraceChooser, run
from bt_dsl.model import Mission, Spec
from bt_dsl.model.evaluate import evaluate
from bt_dsl.model.expr import (
    BinOp,
    Binary,
    Expr,
    Ite,
    NodeRef,
    Temporal,
    UnOp,
    Unary,
    VarRef,
    children,
    walk,
)
from bt_dsl.model.printer import expr as print_expr
from bt_dsl.model.types import BoolType

_CONNECTIVES = {BinOp.AND, BinOp.OR, BinOp.IMPLIES, BinOp.IFF}


@dataclass(frozen=True)
class Mentions:
    """What a formula reads: variable names (environment or blackboard) and node paths."""

    variables: frozenset[str] = frozenset()
    nodes: frozenset[str] = frozenset()


def _formula(spec: Spec | Expr) -> Expr:
    return spec.formula if isinstance(spec, Spec) else spec


def _reads_state(e: Expr) -> bool:
    return any(isinstance(x, (VarRef, NodeRef)) for x in walk(e))


def _has_temporal(e: Expr) -> bool:
    return any(isinstance(x, Temporal) for x in walk(e))


def _is_connective(e: Expr) -> bool:
    if isinstance(e, Temporal):
        return True
    if isinstance(e, Unary):
        return e.op is UnOp.NOT
    if isinstance(e, Binary):
        return e.op in _CONNECTIVES
    # an if-then-else whose branches are formulas; one on numbers sits inside a comparison
    return isinstance(e, Ite) and isinstance(e.type, BoolType)


def spec_atoms(spec: Spec | Expr) -> list[Expr]:
    """The atoms of `spec` (a Spec or its formula), in order of first appearance."""
    out: list[Expr] = []

    def visit(e: Expr) -> None:
        # a sub-formula that still holds a temporal operator (a comparison never should,
        # but the model does not forbid it) cannot be evaluated on one state: go inside
        if _is_connective(e) or _has_temporal(e):
            for c in children(e):
                visit(c)
            return
        if _reads_state(e) and e not in out:
            out.append(e)

    visit(_formula(spec))
    return out


def atom_text(atom: Expr) -> str:
    return print_expr(atom)


def mentions(spec: Spec | Expr) -> Mentions:
    parts = list(walk(_formula(spec)))
    return Mentions(frozenset(x.name for x in parts if isinstance(x, VarRef)),
                    frozenset(x.path for x in parts if isinstance(x, NodeRef)))


def _replay(m: Mission, cex):
    """The interpreter's states 0..n for the counterexample's inputs, or None unless they
    reproduce its ticks exactly (the atom rows must describe the table they sit in)."""
    n = len(cex.ticks) - 1
    trace = run(m, n, TraceChooser(list(cex.inputs), strict=True))
    if [o for o in trace.observations()[: n + 1]] != list(cex.ticks):
        return None
    return trace.states[: n + 1]


def atom_values(m: Mission, spec: Spec, cex) -> list[tuple[bool, ...]] | None:
    """Per atom of `spec_atoms(spec)`, its value in states 0..n of `cex`; None if the
    replay fails in any way (the caller then shows the table without atoms)."""
    try:
        states = _replay(m, cex)
        if states is None:
            return None
        frames = [StateFrame(m, s) for s in states]
        return [tuple(bool(evaluate(a, f)) for f in frames) for a in spec_atoms(spec)]
    except Exception:  # noqa: BLE001 - a display aid must never take the report down
        return None


def faulting_variable(m: Mission, cex) -> str | None:
    """The variable (or `leaf/path.local`) whose assignment faults in tick n + 1, if the
    replay of a `range_ok` counterexample's inputs shows one."""
    n = len(cex.ticks) - 1
    try:
        run(m, n + 1, TraceChooser(list(cex.inputs), strict=True))
    except InterpError as exc:
        fault = exc.fault
        if fault.tick != n + 1 or not fault.variable:
            return None
        leaf = m.node_by_path.get(fault.node)
        action = m.action_defs.get(getattr(leaf, "definition", None))
        if action is not None and any(v.name == fault.variable for v in action.locals):
            return f"{fault.node}.{fault.variable}"  # as the table labels a local
        return fault.variable
    except Exception:  # noqa: BLE001 - as above
        return None
    return None
