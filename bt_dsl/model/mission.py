"""The mission: declarations, the environment model, leaf definitions, the tree and specs.

`Mission` is the one model every reader uses. Built by the front end with names as
written, completed by the passes (`bt_dsl.passes.PIPELINE`): names resolved, types filled
in, the tree expanded into unique node instances (`Mission.root`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from functools import cached_property

from bt_dsl.errors import NO_SPAN, Span
from bt_dsl.model.expr import Expr, Scope
from bt_dsl.model.stmt import Choice, Stmt
from bt_dsl.model.tree import Leaf, Node, walk_tree
from bt_dsl.model.types import Type


@dataclass(frozen=True)
class ConstDecl:
    name: str
    expr: Expr
    value: int | bool | str = 0
    type: Type | None = None
    #: set when the value was given at compile time (`-D NAME=VALUE`): the file's value
    file_value: int | bool | str | None = None
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class EnumDecl:
    name: str
    members: tuple[str, ...]
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)
    member_spans: tuple[Span, ...] = field(default=(), compare=False)


@dataclass(frozen=True)
class TypeExpr:
    """A type as written: `bool`, `int lo..hi` (bounds are constant expressions), or a name."""

    kind: str  # "bool" | "int" | "named"
    lo: Expr | None = None
    hi: Expr | None = None
    name: str = ""
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class VarDecl:
    """A variable. `init` None means any value of its type initially."""

    name: str
    scope: Scope
    type_expr: TypeExpr
    init: Choice | None = None
    type: Type | None = None
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Param:
    name: str
    type_expr: TypeExpr
    type: Type | None = None
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class CheckDef:
    name: str
    params: tuple[Param, ...]
    expr: Expr
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class ActionDef:
    """An action: declared `reads`/`writes`, instance-local variables, body and `on_halt`."""

    name: str
    params: tuple[Param, ...]
    reads: tuple[str, ...]
    writes: tuple[str, ...]
    locals: tuple[VarDecl, ...]
    body: tuple[Stmt, ...]
    on_halt: tuple[Stmt, ...] = ()
    on_halt_doc: str = field(default="", compare=False)
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)
    name_spans: tuple[tuple[str, Span], ...] = field(default=(), compare=False)


@dataclass(frozen=True)
class SubtreeDef:
    name: str
    body: Node
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Assume:
    """A constraint on every sensed environment state (and the initial one)."""

    name: str
    expr: Expr
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Fair:
    """A justice constraint: only runs in which `expr` holds infinitely often count."""

    name: str
    expr: Expr
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Environment:
    vars: tuple[VarDecl, ...] = ()
    update: tuple[Stmt, ...] = ()
    assumes: tuple[Assume, ...] = ()
    fairs: tuple[Fair, ...] = ()
    doc: str = field(default="", compare=False)
    update_doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


class SpecKind(enum.Enum):
    INVARIANT = "invariant"
    LTL = "ltl"
    CTL = "ctl"


@dataclass(frozen=True)
class Spec:
    """A property. Invariants hold after every tick, and in the initial state if `initially`."""

    kind: SpecKind
    name: str
    formula: Expr
    initially: bool = False
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Mission:
    name: str
    consts: tuple[ConstDecl, ...] = ()
    enums: tuple[EnumDecl, ...] = ()
    blackboard: tuple[VarDecl, ...] = ()
    environment: Environment = Environment()
    checks: tuple[CheckDef, ...] = ()
    actions: tuple[ActionDef, ...] = ()
    subtrees: tuple[SubtreeDef, ...] = ()
    tree: Node | None = None
    specs: tuple[Spec, ...] = ()
    doc: str = field(default="", compare=False)
    blackboard_doc: str = field(default="", compare=False)
    #: comments that belong to no item (a file of comments only), printed last
    end_doc: str = field(default="", compare=False)
    blackboard_span: Span = field(default=NO_SPAN, compare=False)
    source: str = field(default="<input>", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)
    #: the instance tree, set by the expand pass; None before it has run
    root: Node | None = field(default=None, compare=False)

    # ---- look-ups for readers (cached: the mission is immutable) ----

    @cached_property
    def variables(self) -> dict[str, VarDecl]:
        """Blackboard and environment variables by name."""
        return {v.name: v for v in (*self.blackboard, *self.environment.vars)}

    @cached_property
    def const_values(self) -> dict[str, int | bool | str]:
        return {c.name: c.value for c in self.consts}

    @cached_property
    def overridden_consts(self) -> tuple[ConstDecl, ...]:
        """The constants whose value was set at compile time (`-D`), in declaration order."""
        return tuple(c for c in self.consts if c.file_value is not None)

    def overridden_json(self) -> dict[str, dict]:
        """`overridden_consts` as the JSON outputs give them: {name: {"value", "file"}}."""
        return {c.name: {"value": c.value, "file": c.file_value} for c in self.overridden_consts}

    @cached_property
    def enum_types(self) -> dict[str, EnumDecl]:
        return {e.name: e for e in self.enums}

    @cached_property
    def check_defs(self) -> dict[str, CheckDef]:
        return {c.name: c for c in self.checks}

    @cached_property
    def action_defs(self) -> dict[str, ActionDef]:
        return {a.name: a for a in self.actions}

    @cached_property
    def nodes(self) -> tuple[Node, ...]:
        """Every node instance in pre-order (empty before expansion)."""
        return tuple(walk_tree(self.root)) if self.root is not None else ()

    @cached_property
    def node_by_path(self) -> dict[str, Node]:
        return {n.path: n for n in self.nodes}  # type: ignore[attr-defined]

    @cached_property
    def leaves(self) -> tuple[Leaf, ...]:
        return tuple(n for n in self.nodes if isinstance(n, Leaf))
