"""Whole-mission checks after resolution and expansion: variables never set, definitions
and variables never used, and nodes that can never be ticked.
"""

from __future__ import annotations

from bt_dsl.errors import Diagnostic, Severity
from bt_dsl.model import (
    Assign,
    Composite,
    CompositeKind,
    Decorator,
    DecoratorKind,
    Leaf,
    LeafKind,
    Mission,
    Node,
    Parallel,
    Return,
    Scope,
    Status,
    walk_stmts,
)
from bt_dsl.model.tree import STATUS_REMAP

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING



def written_vars(m: Mission) -> set[str]:
    out: set[str] = set()
    for a in m.actions:
        for s in walk_stmts((*a.body, *a.on_halt)):
            if isinstance(s, Assign) and s.scope is not Scope.LOCAL:
                out.add(s.target)
    return out


def possible_statuses(m: Mission, n: Node) -> frozenset[Status]:
    """An over-approximation of the statuses `n` can return when ticked."""
    if isinstance(n, Leaf):
        if n.kind is LeafKind.CHECK:
            return frozenset({S, F})
        a = m.action_defs.get(n.definition)
        if a is None:
            return frozenset({S, F, R})
        st = {st for s in walk_stmts(a.body) if isinstance(s, Return) for st in s.statuses}
        return frozenset(st) or frozenset({S, F, R})
    if isinstance(n, Decorator):
        child = possible_statuses(m, n.child)
        if n.kind in STATUS_REMAP:
            return frozenset(STATUS_REMAP[n.kind].get(s, s) for s in child)
        if n.kind is DecoratorKind.REPEAT:
            return frozenset({R} | ({F} & child) | ({S} if S in child else set())) | (
                {R} if S in child else frozenset())
        if n.kind is DecoratorKind.RETRY:
            return frozenset({R} | ({S} & child) | ({F} if F in child else set()))
        if n.kind is DecoratorKind.TIMEOUT:
            return child | {F}
        return child | {F} if n.kind is DecoratorKind.ONE_SHOT else child
    if isinstance(n, Composite):
        kids = [possible_statuses(m, c) for c in n.children]
        if not kids:
            return frozenset({S}) if n.kind is CompositeKind.SEQUENCE else frozenset({F})
        out: set[Status] = set()
        for k in kids:
            out |= k - {S} if n.kind is CompositeKind.SEQUENCE else k - {F}
        last = kids[-1]
        out |= ({S} & last) if n.kind is CompositeKind.SEQUENCE else ({F} & last)
        return frozenset(out)
    if isinstance(n, Parallel):
        return frozenset({S, F, R})
    return frozenset({S, F, R})


def lint(m: Mission, reads: set[str], used_defs: set[str]) -> list[Diagnostic]:
    diags: list[Diagnostic] = []
    written = written_vars(m)
    for v in m.blackboard:
        if v.name in reads and v.name not in written and v.init is None:
            diags.append(Diagnostic(
                "E145", f"blackboard variable '{v.name}' is read but never written nor initialised",
                v.span, f"give it an initial value ('{v.name}: {v.type} = ...'), let an action write it, "
                        "or make it an environment variable if the world sets it"))
    for v in (*m.blackboard, *m.environment.vars):
        if v.name not in reads and v.name not in written and not _env_assigned(m, v.name):
            diags.append(Diagnostic("W201", f"variable '{v.name}' is never used", v.span,
                                    "remove it, or read it in a check, action or spec", Severity.WARNING))
    for a in m.actions:
        for loc in a.locals:
            used = any(isinstance(s, Assign) and s.target == loc.name for s in walk_stmts((*a.body, *a.on_halt)))
            if not used and loc.name not in _local_reads(a):
                diags.append(Diagnostic("W201", f"local '{loc.name}' of '{a.name}' is never used", loc.span,
                                        "remove it", Severity.WARNING))
    for d in (*m.checks, *m.actions, *m.subtrees):
        if d.name not in used_defs:
            diags.append(Diagnostic("W202", f"'{d.name}' is defined but not used in the tree", d.span,
                                    "insert it in the tree or remove it", Severity.WARNING))
    if m.root is not None:
        _unreachable(m, m.root, diags)
    return diags


def _env_assigned(m: Mission, name: str) -> bool:
    return any(isinstance(s, Assign) and s.target == name for s in walk_stmts(m.environment.update))


def _local_reads(a) -> set[str]:
    from bt_dsl.model.expr import VarRef, walk
    from bt_dsl.model.stmt import Exactly, If, InRange, OneOf

    out: set[str] = set()
    for s in walk_stmts((*a.body, *a.on_halt)):
        exprs = []
        if isinstance(s, If):
            exprs = [c for c, _ in s.branches]
        elif isinstance(s, Assign):
            v = s.value
            exprs = [v.expr] if isinstance(v, Exactly) else list(v.items) if isinstance(v, OneOf) else (
                [v.lo, v.hi] if isinstance(v, InRange) else [])
        for e in exprs:
            out |= {x.name for x in walk(e) if isinstance(x, VarRef) and x.scope is Scope.LOCAL}
    return out


def _unreachable(m: Mission, n: Node, diags: list[Diagnostic]) -> None:
    if isinstance(n, Composite):
        stop = S if n.kind is CompositeKind.SEQUENCE else F
        for i, c in enumerate(n.children[:-1]):
            if stop not in possible_statuses(m, c):
                first = n.children[i + 1]
                what = "succeed" if stop is S else "fail"
                diags.append(Diagnostic(
                    "W203", f"'{first.name}' can never be ticked: '{c.name}' never returns {stop.value}",  # type: ignore[attr-defined]
                    first.span, f"in a {n.kind.value} the next child runs only when the previous one "
                                f"can {what}; reorder or remove", Severity.WARNING))
                break
    for c in getattr(n, "children", ()):
        _unreachable(m, c, diags)
