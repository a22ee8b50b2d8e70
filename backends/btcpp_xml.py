"""The BehaviorTree.CPP v4 backend: the mission's tree as BT.CPP XML (`<root BTCPP_format="4">`).

Only the tree is emitted: composites and decorators map to BT.CPP's built-in nodes of the
same meaning, and every check or action instance becomes a node of the leaf's type (its
definition's name, declared in `<TreeNodesModel>`) named by its path, so that one
registration per definition serves every instance and the instance (its arguments) is
found from the node's name. Leaves take no ports: the variables are read and written on the
blackboard (environment and blackboard variables under their own names), which the host
program implements (e.g. with the C++ backend's classes).

BT.CPP's own `Sequence` and `Fallback` have memory; `ReactiveSequence` and
`ReactiveFallback` restart from the first child every tick, so the memory flag decides the
node; an empty sequence is `AlwaysSuccess`, an empty selector `AlwaysFailure` (BT.CPP's
composites need children). What has no BT.CPP node with the model's tick semantics is a positioned "unsupported"
diagnostic (E191), never an approximation:

- `parallel`: BT.CPP's Parallel decides after each child (a child's failure ends it before
  the later children are ticked) and never re-ticks completed children, where py_trees ticks
  every child and then decides;
- `repeat` and `retry`: BT.CPP's Repeat and RetryUntilSuccessful tick their child again in
  the same tick, the model's counts one try per tick;
- `timeout`: BT.CPP's Timeout counts milliseconds, the model's counts ticks;
- `failure_is_running`, `running_is_failure`, `running_is_success` and
  `one_shot(on_success)`: no built-in node.
"""

from __future__ import annotations

import re
from xml.sax.saxutils import quoteattr

from bt_dsl.codegen import header_lines

from bt_dsl.errors import BtError, Diagnostic
from bt_dsl.model import (
    Composite,
    CompositeKind,
    Decorator,
    DecoratorKind,
    Leaf,
    LeafKind,
    Mission,
    Node,
    OneShotPolicy,
    Parallel,
)

TARGET = "btcpp-xml"

#: What the backend can express (see the module docstring for what it cannot).
CAPABILITIES = frozenset({
    "sequence", "selector", "memory", "inverter", "failure_is_success", "success_is_failure",
    "success_is_running", "one_shot.on_completion", "check", "action", "params",
})

#: model node -> BT.CPP v4 node (and its fixed attributes)
COMPOSITES = {
    (CompositeKind.SEQUENCE, True): "Sequence",
    (CompositeKind.SEQUENCE, False): "ReactiveSequence",
    (CompositeKind.SELECTOR, True): "Fallback",
    (CompositeKind.SELECTOR, False): "ReactiveFallback",
}
DECORATORS = {
    DecoratorKind.INVERTER: ("Inverter", ""),
    DecoratorKind.FAILURE_IS_SUCCESS: ("ForceSuccess", ""),
    DecoratorKind.SUCCESS_IS_FAILURE: ("ForceFailure", ""),
    DecoratorKind.SUCCESS_IS_RUNNING: ("KeepRunningUntilFailure", ""),
}
_WHY = {
    DecoratorKind.REPEAT: "BT.CPP's Repeat ticks its child again within the same tick",
    DecoratorKind.RETRY: "BT.CPP's RetryUntilSuccessful ticks its child again within the same tick",
    DecoratorKind.TIMEOUT: "BT.CPP's Timeout counts milliseconds, the model's timeout counts ticks",
    DecoratorKind.FAILURE_IS_RUNNING: "BT.CPP has no built-in failure_is_running node",
    DecoratorKind.RUNNING_IS_FAILURE: "BT.CPP has no built-in running_is_failure node",
    DecoratorKind.RUNNING_IS_SUCCESS: "BT.CPP has no built-in running_is_success node",
}


#: node IDs BT.CPP v4 registers itself: a leaf definition of the same name gets a trailing `_`
BUILTIN_IDS = frozenset("""
Sequence SequenceWithMemory ReactiveSequence Fallback ReactiveFallback Parallel ParallelAll
IfThenElse WhileDoElse Switch2 Switch3 Switch4 Switch5 Switch6 Inverter ForceSuccess
ForceFailure AlwaysSuccess AlwaysFailure Repeat RetryUntilSuccessful KeepRunningUntilFailure
RunOnce Timeout Delay Precondition ScriptCondition Script SetBlackboard UnsetBlackboard Sleep
SubTree LoopInt LoopBool LoopDouble LoopString WasEntryUpdated SkipUnlessUpdated
WaitValueUpdate TryCatch EntryUpdatedAction EntryUpdatedDecorator
""".split())


def leaf_id(definition: str) -> str:
    """The BT.CPP node ID of a check or action definition."""
    return definition + "_" if definition in BUILTIN_IDS else definition


def unsupported(m: Mission) -> list[Diagnostic]:
    out = []
    for n in m.nodes:
        if isinstance(n, Parallel):
            out.append(Diagnostic(
                "E191", f"parallel '{n.path}' cannot be expressed in BehaviorTree.CPP", n.span,
                "BT.CPP's Parallel decides after each child and skips completed children; "
                "py_trees' (the model's) ticks every child, then decides"))
        elif isinstance(n, Decorator):
            if n.kind in _WHY:
                out.append(Diagnostic("E191", f"{n.kind.value} '{n.path}' cannot be expressed in "
                                      "BehaviorTree.CPP", n.span, _WHY[n.kind]))
            elif n.kind is DecoratorKind.ONE_SHOT and n.policy is OneShotPolicy.ON_SUCCESS:
                out.append(Diagnostic("E191", f"one_shot(on_success) '{n.path}' cannot be expressed in "
                                      "BehaviorTree.CPP", n.span,
                                      "BT.CPP's RunOnce also keeps a failure; one_shot(on_completion) maps to it"))
    return out


def tree_id(m: Mission) -> str:
    return re.sub(r"\W", "_", m.name or "mission") or "mission"


def _node(n: Node, depth: int, out: list[str]) -> None:
    pad = "  " * depth
    name = quoteattr(n.path)  # type: ignore[attr-defined]
    if isinstance(n, Leaf):
        out.append(f"{pad}<{leaf_id(n.definition)} name={name}/>")
        return
    if isinstance(n, Composite) and not n.children:
        # BT.CPP wants children; py_trees' empty sequence succeeds and empty selector fails
        always = "AlwaysSuccess" if n.kind is CompositeKind.SEQUENCE else "AlwaysFailure"
        out.append(f"{pad}<{always} name={name}/>")
        return
    if isinstance(n, Composite):
        tag, attrs = COMPOSITES[(n.kind, n.memory)], ""
    elif isinstance(n, Decorator) and n.kind is DecoratorKind.ONE_SHOT:
        tag, attrs = "RunOnce", ' then_skip="false"'
    else:
        tag, attrs = DECORATORS[n.kind]  # type: ignore[union-attr]
    children = getattr(n, "children", ())
    if not children:
        out.append(f"{pad}<{tag} name={name}{attrs}/>")
        return
    out.append(f"{pad}<{tag} name={name}{attrs}>")
    for c in children:
        _node(c, depth + 1, out)
    out.append(f"{pad}</{tag}>")


def emit(mission: Mission, options) -> dict[str, str]:
    """`{"<mission>.xml": text}`: the tree and the model of its leaf node types."""
    diags = unsupported(mission)
    if diags:
        raise BtError(diags)
    source = options.source_name if options.source_name != "<input>" else mission.source
    tid = tree_id(mission)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>']
    lines += [f"<!-- {ln.replace('--', '- -')} -->" for ln in header_lines(source, TARGET, mission.overridden_consts)]
    lines.append("<!-- Leaves take no ports: variables live on the blackboard under their own names. -->")
    lines.append(f'<root BTCPP_format="4" main_tree_to_execute={quoteattr(tid)}>')
    lines.append(f"  <BehaviorTree ID={quoteattr(tid)}>")
    _node(mission.root, 2, lines)  # type: ignore[arg-type]
    lines.append("  </BehaviorTree>")
    lines.append("  <TreeNodesModel>")
    used = {n.definition: n.kind for n in mission.leaves}
    for d in (*mission.checks, *mission.actions):
        if d.name in used:
            tag = "Condition" if used[d.name] is LeafKind.CHECK else "Action"
            lines.append(f"    <{tag} ID={quoteattr(leaf_id(d.name))}/>")
    lines.append("  </TreeNodesModel>")
    lines.append("</root>")
    return {f"{tid}.xml": "\n".join(lines) + "\n"}
