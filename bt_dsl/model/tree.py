"""Tree nodes: composites, parallels, decorators, leaves, and subtree insertions.

The front end builds the tree as written (`Ref` for a leaf or subtree name). The expand pass
turns it into the instance tree: every `Ref` becomes a `Leaf` (check or action) or the
subtree's nodes, and every node gets a unique `path` such as `priorities/track/Tracking`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from bt_dsl.errors import NO_SPAN, Span
from bt_dsl.model.expr import Expr
from bt_dsl.model.types import Status


class CompositeKind(enum.Enum):
    SEQUENCE = "sequence"
    SELECTOR = "selector"


class ParallelPolicy(enum.Enum):
    SUCCESS_ON_ALL = "success_on_all"
    SUCCESS_ON_ONE = "success_on_one"
    SUCCESS_ON_SELECTED = "success_on_selected"


class DecoratorKind(enum.Enum):
    INVERTER = "inverter"
    SUCCESS_IS_FAILURE = "success_is_failure"
    FAILURE_IS_SUCCESS = "failure_is_success"
    FAILURE_IS_RUNNING = "failure_is_running"
    RUNNING_IS_FAILURE = "running_is_failure"
    RUNNING_IS_SUCCESS = "running_is_success"
    SUCCESS_IS_RUNNING = "success_is_running"
    REPEAT = "repeat"
    RETRY = "retry"
    ONE_SHOT = "one_shot"
    TIMEOUT = "timeout"

    @property
    def takes_count(self) -> bool:
        return self in (DecoratorKind.REPEAT, DecoratorKind.RETRY, DecoratorKind.TIMEOUT)


class OneShotPolicy(enum.Enum):
    ON_SUCCESS = "on_success"
    ON_COMPLETION = "on_completion"


#: what each status-remapping decorator makes of its child's status (others pass through),
#: as py_trees' decorators do; every reader of the tree uses this one table
STATUS_REMAP: dict[DecoratorKind, dict[Status, Status]] = {
    DecoratorKind.INVERTER: {Status.SUCCESS: Status.FAILURE, Status.FAILURE: Status.SUCCESS},
    DecoratorKind.SUCCESS_IS_FAILURE: {Status.SUCCESS: Status.FAILURE},
    DecoratorKind.FAILURE_IS_SUCCESS: {Status.FAILURE: Status.SUCCESS},
    DecoratorKind.FAILURE_IS_RUNNING: {Status.FAILURE: Status.RUNNING},
    DecoratorKind.RUNNING_IS_FAILURE: {Status.RUNNING: Status.FAILURE},
    DecoratorKind.RUNNING_IS_SUCCESS: {Status.RUNNING: Status.SUCCESS},
    DecoratorKind.SUCCESS_IS_RUNNING: {Status.SUCCESS: Status.RUNNING},
}

#: the child statuses after which `one_shot(policy)` keeps returning that status
ONE_SHOT_ENDS: dict[OneShotPolicy, tuple[Status, ...]] = {
    OneShotPolicy.ON_SUCCESS: (Status.SUCCESS,),
    OneShotPolicy.ON_COMPLETION: (Status.SUCCESS, Status.FAILURE),
}


class LeafKind(enum.Enum):
    CHECK = "check"
    ACTION = "action"


@dataclass(frozen=True)
class Node:
    """Base of tree nodes. `name` is as written or derived; `path` is set by expansion."""


@dataclass(frozen=True)
class Composite(Node):
    kind: CompositeKind
    memory: bool
    children: tuple[Node, ...]
    name: str = ""
    path: str = ""
    named: bool = False
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)


@dataclass(frozen=True)
class Parallel(Node):
    policy: ParallelPolicy
    synchronise: bool
    children: tuple[Node, ...]
    selected: tuple[str, ...] = ()
    name: str = ""
    path: str = ""
    named: bool = False
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)
    selected_spans: tuple[Span, ...] = field(default=(), compare=False)


@dataclass(frozen=True)
class Decorator(Node):
    kind: DecoratorKind
    child: Node
    count: Expr | None = None
    count_value: int = 0
    policy: OneShotPolicy | None = None
    name: str = ""
    path: str = ""
    named: bool = False
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)

    @property
    def children(self) -> tuple[Node, ...]:
        return (self.child,)


@dataclass(frozen=True)
class Ref(Node):
    """A name in the tree as written: a check, an action or a subtree, with arguments."""

    target: str
    args: tuple[Expr, ...] = ()
    alias: str = ""
    has_parens: bool = False
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)

    @property
    def children(self) -> tuple[Node, ...]:
        return ()


@dataclass(frozen=True)
class Leaf(Node):
    """An instance of a check or an action. `args` are evaluated constants, by parameter."""

    kind: LeafKind
    definition: str
    args: tuple[tuple[str, int | bool | str], ...] = ()
    name: str = ""
    path: str = ""
    doc: str = field(default="", compare=False)
    span: Span = field(default=NO_SPAN, compare=False)

    @property
    def children(self) -> tuple[Node, ...]:
        return ()

    @property
    def arg_values(self) -> dict[str, int | bool | str]:
        return dict(self.args)


def node_children(n: Node) -> tuple[Node, ...]:
    return n.children  # type: ignore[attr-defined]


def walk_tree(root: Node):
    """Every node below `root` (pre-order, `root` first, children left to right)."""
    stack = [root]
    while stack:
        cur = stack.pop()
        yield cur
        stack.extend(reversed(node_children(cur)))
