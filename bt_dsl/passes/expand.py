"""Tree expansion: leaf and subtree references become node instances with unique paths.

Each insertion of a subtree is a distinct copy. A node's name is its alias (`as NAME`), its
written name, or what it is (`Surface`, `sequence`, `inverter`); siblings that would share a
name are numbered (`GoTo`, `GoTo_2`). Paths join names with `/` from the root. Specs name
nodes by any unique trailing part of their path (`Tracking`, `track.Tracking`).
"""

from __future__ import annotations

import difflib
from dataclasses import replace

from bt_dsl.errors import Diagnostic, Span
from bt_dsl.model import (
    Composite,
    Decorator,
    DecoratorKind,
    Expr,
    IntType,
    Leaf,
    LeafKind,
    Mission,
    Node,
    NodeRef,
    Parallel,
    ParallelPolicy,
    Ref,
    same_kind,
)
from bt_dsl.model.expr import Binary, Call, InSet, Ite, Temporal, Unary
from bt_dsl.passes.resolve import Ctx, Resolver, Scope_

#: How deep subtree insertions may nest before we call it runaway growth.
MAX_INSTANCES = 200_000


class Expander:
    def __init__(self, m: Mission, resolver: Resolver):
        self.m = m
        self.r = resolver
        self.diags = resolver.diags
        self.subtrees = {s.name: s for s in m.subtrees}
        self.used_defs: set[str] = set()
        self.count = 0

    def error(self, code, msg, span, hint=""):
        self.diags.append(Diagnostic(code, msg, span, hint))

    def expand(self, n: Node, parent: str, stack: tuple[str, ...], name_hint: str = "") -> Node | None:
        self.count += 1
        if self.count > MAX_INSTANCES:
            if self.count == MAX_INSTANCES + 1:
                self.error("E109", f"the tree expands to more than {MAX_INSTANCES} nodes", n.span,
                           "subtrees inserted inside each other multiply; reduce the nesting")
            return None
        if isinstance(n, Ref):
            return self.ref(n, parent, stack, name_hint)
        if isinstance(n, (Composite, Parallel, Decorator)):
            name = name_hint or n.name or _kind_name(n)
            path = f"{parent}/{name}" if parent else name
            kids = self.children(n.children, path, stack)
            if isinstance(n, Decorator):
                return self.decorator(n, kids, name, path)
            if isinstance(n, Parallel):
                self.check_selected(n, kids)
                return replace(n, children=tuple(kids), name=name, path=path)
            return replace(n, children=tuple(kids), name=name, path=path)
        return n

    def children(self, children, path, stack) -> list[Node]:
        """Expand siblings, numbering names that would clash."""
        out: list[Node] = []
        written = [self.written_name(c) for c in children]
        # a number never takes a name a sibling is written with (`Seen, Seen, Seen as Seen_2`
        # gives Seen, Seen_3, Seen_2): paths must stay unique
        reserved, taken = set(written), set()
        for c, base in zip(children, written):
            name, k = base, 1
            while name in taken:
                k += 1
                name = f"{base}_{k}"
                if name in reserved:
                    name = base
            taken.add(name)
            e = self.expand(c, path, stack, name)
            if e is not None:
                out.append(e)
        if not out and children == ():
            pass
        return out

    def written_name(self, n: Node) -> str:
        if isinstance(n, Ref):
            if n.alias:
                return n.alias
            sub = self.subtrees.get(n.target)
            if sub is not None and getattr(sub.body, "named", False):
                return sub.body.name  # type: ignore[attr-defined]
            return n.target
        return n.name or _kind_name(n)  # type: ignore[attr-defined]

    def ref(self, n: Ref, parent: str, stack, name_hint: str = "") -> Node | None:
        name = name_hint or self.written_name(n)
        if n.target in self.subtrees:
            self.used_defs.add(n.target)
            if n.target in stack:
                cycle = " -> ".join((*stack[stack.index(n.target):], n.target))
                self.error("E109", f"subtree '{n.target}' contains itself ({cycle})", n.span,
                           "a tree is finite: break the cycle")
                return None
            if n.args:
                self.error("E108", f"subtree '{n.target}' takes no arguments", n.span,
                           "subtrees are inserted by name; parameters belong to checks and actions")
            body = self.subtrees[n.target].body
            return self.expand(body, parent, (*stack, n.target), name)
        kind, params = None, ()
        if n.target in self.m.check_defs:
            kind, params = LeafKind.CHECK, self.m.check_defs[n.target].params
        elif n.target in self.m.action_defs:
            kind, params = LeafKind.ACTION, self.m.action_defs[n.target].params
        if kind is None:
            known = {*self.m.check_defs, *self.m.action_defs, *self.subtrees}
            self.error("E102", f"no check, action or subtree named '{n.target}'", n.span,
                       _close(n.target, known) or "define it with 'check', 'action' or 'subtree'")
            return None
        self.used_defs.add(n.target)
        if len(n.args) != len(params):
            self.error("E108", f"'{n.target}' takes {len(params)} argument"
                       f"{'' if len(params) == 1 else 's'}, {len(n.args)} given", n.span,
                       f"write {n.target}({', '.join(p.name for p in params)})" if params
                       else f"write {n.target} without arguments")
            return None
        args = []
        for p, a in zip(params, n.args):
            e, t = self.r.expr(a, Scope_(Ctx.CONST))
            value = self.r.const_value(e)
            if value is None or t is None or p.type is None:
                continue
            if not same_kind(t, p.type):
                self.error("E140", f"parameter '{p.name}' of '{n.target}' is {p.type}, this is {t}", a.span)
                continue
            if isinstance(p.type, IntType) and not p.type.contains(value):  # type: ignore[arg-type]
                self.error("E106", f"{value} is outside the range {p.type.lo}..{p.type.hi} of "
                           f"parameter '{p.name}'", a.span, "pass a value inside the declared range")
            args.append((p.name, value))
        path = f"{parent}/{name}" if parent else name
        return Leaf(kind, n.target, tuple(args), name=name, path=path, doc=n.doc, span=n.span)

    def decorator(self, n: Decorator, kids, name, path) -> Node | None:
        if not kids:
            return None
        count_value = 0
        if n.kind.takes_count:
            if n.count is None:
                self.error("E114", f"{n.kind.value} needs a count: '{n.kind.value}(3) {{ ... }}'", n.span)
            else:
                e, t = self.r.expr(n.count, Scope_(Ctx.CONST))
                v = self.r.const_value(e)
                if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                    if v is not None:
                        self.error("E114", f"{n.kind.value} needs a count of at least 1, not {v}", n.count.span)
                else:
                    count_value = v
                n = replace(n, count=e)
        elif n.kind is DecoratorKind.ONE_SHOT:
            if n.policy is None:
                self.error("E115", "one_shot needs a policy: one_shot(on_success) or one_shot(on_completion)",
                           n.span, "on_success: done after a success; on_completion: after success or failure")
        elif n.count is not None or n.policy is not None:
            self.error("E115", f"{n.kind.value} takes no argument", n.span, f"write '{n.kind.value} {{ ... }}'")
        if n.policy is not None and n.kind.takes_count:  # the others said "takes no argument"
            self.error("E115", f"{n.kind.value} takes no policy", n.span, "")
        return replace(n, child=kids[0], name=name, path=path, count_value=count_value)

    def check_selected(self, n: Parallel, kids) -> None:
        if n.policy is not ParallelPolicy.SUCCESS_ON_SELECTED:
            return
        names = [k.name for k in kids]  # type: ignore[attr-defined]
        spans = n.selected_spans or (n.span,) * len(n.selected)
        for s, sp in zip(n.selected, spans):
            if s not in names:
                self.error("E116", f"success_on_selected names '{s}', which is not a child of this parallel",
                           sp, _close(s, names) or f"children: {', '.join(names)}")
        if not n.selected:
            self.error("E116", "success_on_selected needs at least one child name", n.span)


def _kind_name(n: Node) -> str:
    if isinstance(n, Composite):
        return n.kind.value
    if isinstance(n, Parallel):
        return "parallel"
    if isinstance(n, Decorator):
        return n.kind.value
    return "node"


def _close(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.7)
    return f"did you mean '{close[0]}'?" if close else ""


def bind_node_refs(e: Expr, nodes: list[Node], diags: list[Diagnostic]) -> Expr:
    """Give every `NodeRef` in `e` the path of the one node it names."""
    if isinstance(e, NodeRef):
        want = e.written
        hits = [n for n in nodes if tuple(n.path.split("/"))[-len(want):] == want]  # type: ignore[attr-defined]
        # a whole path names its node even when it is also the tail of a longer path
        # (`root` for the root while `root.a.root` exists)
        exact = [n for n in hits if tuple(n.path.split("/")) == want]  # type: ignore[attr-defined]
        if len(exact) == 1:
            hits = exact
        if len(hits) == 1:
            return replace(e, path=hits[0].path)  # type: ignore[attr-defined]
        written = ".".join(want)
        if not hits:
            names = {n.name for n in nodes}  # type: ignore[attr-defined]
            diags.append(Diagnostic("E133", f"no node named '{written}' in the tree", e.span,
                                    _close(want[-1], names) or "name the node with 'as NAME' and refer to that"))
        else:
            shown = ", ".join(".".join(h.path.split("/")) for h in hits[:4])  # type: ignore[attr-defined]
            diags.append(Diagnostic("E132", f"'{written}' names {len(hits)} nodes: {shown}", e.span,
                                    "write more of its path ('parent.name') or give it a unique name with 'as'"))
        return e
    if isinstance(e, Unary):
        return replace(e, arg=bind_node_refs(e.arg, nodes, diags))
    if isinstance(e, Binary):
        return replace(e, left=bind_node_refs(e.left, nodes, diags), right=bind_node_refs(e.right, nodes, diags))
    if isinstance(e, Ite):
        return replace(e, cond=bind_node_refs(e.cond, nodes, diags), then=bind_node_refs(e.then, nodes, diags),
                       other=bind_node_refs(e.other, nodes, diags))
    if isinstance(e, InSet):
        return replace(e, elem=bind_node_refs(e.elem, nodes, diags),
                       items=tuple(bind_node_refs(i, nodes, diags) for i in e.items))
    if isinstance(e, (Call, Temporal)):
        return replace(e, args=tuple(bind_node_refs(a, nodes, diags) for a in e.args))
    return e


def expand(m: Mission, resolver: Resolver) -> tuple[Mission, set[str]]:
    """The instance tree (`Mission.root`) and specs bound to node paths; also the used defs."""
    ex = Expander(m, resolver)
    root = None
    if m.tree is None:
        ex.error("E160", "the file declares no tree", Span(1, 1, 1, 1, m.source),
                 "a mission needs 'tree NODE', e.g. 'tree sequence(memory) main { ... }'")
    else:
        root = ex.expand(m.tree, "", ())
    from bt_dsl.model.tree import walk_tree

    nodes = list(walk_tree(root)) if root is not None else []
    specs = tuple(replace(s, formula=bind_node_refs(s.formula, nodes, ex.diags)) for s in m.specs)
    fairs = tuple(replace(f, expr=bind_node_refs(f.expr, nodes, ex.diags)) for f in m.environment.fairs)
    env = replace(m.environment, fairs=fairs)
    return replace(m, root=root, specs=specs, environment=env), ex.used_defs
