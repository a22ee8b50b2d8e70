"""Print a mission back as canonical `.bt` text (`bt-compile fmt`).

Works on the model as built or as resolved. Parentheses appear only where precedence needs
them; comments (`doc`) are kept, above their item or, for a one-line item with a one-line
comment, beside it. Parse -> print -> parse gives an equal model.
"""

from __future__ import annotations

from bt_dsl.model.expr import (
    BinOp,
    Binary,
    BoolLit,
    Call,
    ConstRef,
    EnumLit,
    Expr,
    InSet,
    IntLit,
    Ite,
    Name,
    NodeRef,
    ParamRef,
    StatusLit,
    Temporal,
    TemporalOp,
    UnOp,
    Unary,
    VarRef,
)
from bt_dsl.model.docs import split_doc
from bt_dsl.model.mission import ActionDef, CheckDef, Mission, Param, Spec, SubtreeDef, TypeExpr, VarDecl
from bt_dsl.model.stmt import AnyValue, Assign, Exactly, If, InRange, OneOf, Return
from bt_dsl.model.tree import Composite, Decorator, Leaf, Parallel, ParallelPolicy, Ref

INDENT = "  "
WIDTH = 100

# precedence levels, loosest first (see grammar/bt.lark)
ITE, IFF, IMPLIES, UNTIL, OR, AND, NOT, CMP, SUM, PROD, NEG, ATOM = range(12)

_LEVEL = {
    BinOp.IFF: IFF, BinOp.IMPLIES: IMPLIES, BinOp.OR: OR, BinOp.AND: AND,
    BinOp.EQ: CMP, BinOp.NE: CMP, BinOp.LT: CMP, BinOp.LE: CMP, BinOp.GT: CMP, BinOp.GE: CMP,
    BinOp.ADD: SUM, BinOp.SUB: SUM, BinOp.MUL: PROD, BinOp.DIV: PROD, BinOp.MOD: PROD,
}


def level(e: Expr) -> int:
    if isinstance(e, Ite):
        return ITE
    if isinstance(e, Binary):
        return _LEVEL[e.op]
    if isinstance(e, Temporal):
        if e.op in (TemporalOp.AU, TemporalOp.EU):
            return ATOM
        return UNTIL if e.op.arity == 2 else NOT
    if isinstance(e, Unary):
        return NOT if e.op is UnOp.NOT else NEG
    if isinstance(e, InSet):
        return CMP
    if isinstance(e, IntLit) and e.value < 0:
        return NEG
    return ATOM


def expr(e: Expr, need: int = ITE) -> str:
    """`e` as source text, parenthesised if its precedence is below `need`."""
    text = _expr(e)
    return f"({text})" if level(e) < need else text


def _expr(e: Expr) -> str:
    if isinstance(e, BoolLit):
        return "true" if e.value else "false"
    if isinstance(e, IntLit):
        return str(e.value)
    if isinstance(e, StatusLit):
        return e.value.value
    if isinstance(e, Name):
        return ".".join(e.parts)
    if isinstance(e, (VarRef, ConstRef, ParamRef)):
        return e.name
    if isinstance(e, EnumLit):
        return f"{e.enum}.{e.member}" if e.qualified else e.member
    if isinstance(e, NodeRef):
        return ".".join((*e.written, e.attr.value))
    if isinstance(e, Unary):
        if e.op is UnOp.NOT:
            return f"not {expr(e.arg, NOT)}"
        return f"-{expr(e.arg, NEG)}"
    if isinstance(e, Binary):
        lv = _LEVEL[e.op]
        if e.op is BinOp.IMPLIES:
            left, right = lv + 1, lv
        elif lv in (IFF, CMP):
            left, right = lv + 1, lv + 1
        else:
            left, right = lv, lv + 1
        return f"{expr(e.left, left)} {e.op.value} {expr(e.right, right)}"
    if isinstance(e, Ite):
        return f"if {expr(e.cond)} then {expr(e.then)} else {expr(e.other)}"
    if isinstance(e, InSet):
        return f"{expr(e.elem, SUM)} in {{{', '.join(expr(i) for i in e.items)}}}"
    if isinstance(e, Call):
        return f"{e.func.value}({', '.join(expr(a) for a in e.args)})"
    if isinstance(e, Temporal):
        if e.op in (TemporalOp.AU, TemporalOp.EU):
            q = "A" if e.op is TemporalOp.AU else "E"
            return f"{q} [{expr(e.args[0], OR)} U {expr(e.args[1], OR)}]"
        if e.op.arity == 2:
            return f"{expr(e.args[0], OR)} {e.op.value} {expr(e.args[1], OR)}"
        return f"{e.op.value} {expr(e.args[0], NOT)}"
    raise TypeError(f"cannot print {type(e).__name__}")


def type_text(t: TypeExpr) -> str:
    if t.kind == "bool":
        return "bool"
    if t.kind == "int":
        return f"int {expr(t.lo, SUM)}..{expr(t.hi, SUM)}"
    return t.name


def choice(c) -> str:
    if isinstance(c, Exactly):
        return expr(c.expr)
    if isinstance(c, OneOf):
        return "{" + ", ".join(expr(i) for i in c.items) + "}"
    if isinstance(c, InRange):
        return f"{expr(c.lo, SUM)}..{expr(c.hi, SUM)}"
    if isinstance(c, AnyValue):
        return "any"
    raise TypeError(type(c).__name__)


class _Out:
    def __init__(self):
        self.lines: list[str] = []

    def item(self, depth: int, lines: list[str], doc: str) -> None:
        """Emit `lines` at `depth` with their comments: leading ones above, a trailing one
        beside the first line, as they were written."""
        pad = INDENT * depth
        leading, trailing = split_doc(doc)
        for d in leading:
            self.lines.append(f"{pad}# {d}".rstrip())
        for i, ln in enumerate(lines):
            text = pad + ln if ln else ""
            if i == 0 and trailing is not None:
                text = f"{text}  # {trailing}".rstrip()
            self.lines.append(text)

    def blank(self) -> None:
        if self.lines and self.lines[-1] != "":
            self.lines.append("")


def _var(v: VarDecl) -> str:
    init = f" = {choice(v.init)}" if v.init is not None else ""
    return f"{v.name}: {type_text(v.type_expr)}{init}"


def _params(ps: tuple[Param, ...]) -> str:
    return "(" + ", ".join(f"{p.name}: {type_text(p.type_expr)}" for p in ps) + ")" if ps else ""


def _stmts(out: _Out, stmts, depth: int) -> None:
    for s in stmts:
        if isinstance(s, Assign):
            out.item(depth, [f"{s.target} := {choice(s.value)}"], s.doc)
        elif isinstance(s, Return):
            out.item(depth, ["return " + " | ".join(st.value for st in s.statuses)], s.doc)
        elif isinstance(s, If):
            sub = _Out()
            for i, (cond, body) in enumerate(s.branches):
                head = "if" if i == 0 else "} elif"
                sub.lines.append(f"{head} {expr(cond)} {{")
                _stmts(sub, body, 1)
            if s.orelse:
                sub.lines.append("} else {")
                _stmts(sub, s.orelse, 1)
            sub.lines.append("}")
            out.item(depth, sub.lines, s.doc)


def _block(out: _Out, head: str, stmts, depth: int, doc: str) -> None:
    sub = _Out()
    sub.lines.append(head + " {")
    _stmts(sub, stmts, 1)
    sub.lines.append("}")
    out.item(depth, sub.lines, doc)


def _node_lines(n) -> list[str]:
    if isinstance(n, Ref):
        args = "(" + ", ".join(expr(a) for a in n.args) + ")" if n.has_parens or n.args else ""
        alias = f" as {n.alias}" if n.alias else ""
        return [f"{n.target}{args}{alias}"]
    if isinstance(n, Leaf):
        return [n.definition + (f" as {n.name}" if n.name != n.definition else "")]
    name = f" {n.name}" if getattr(n, "named", False) else ""
    if isinstance(n, Decorator):
        if n.count is not None:
            arg = f"({expr(n.count)})"
        elif n.policy is not None:
            arg = f"({n.policy.value})"
        else:
            arg = ""
        head = f"{n.kind.value}{arg}{name}"
        child = _node_out(n.child)
        if len(child) == 1 and not _has_doc(n.child):
            return [f"{head} {{ {child[0]} }}"]
        return [f"{head} {{", *(INDENT + c for c in child), "}"]
    if isinstance(n, Composite):
        head = f"{n.kind.value}({'memory' if n.memory else 'reactive'}){name}"
    else:
        assert isinstance(n, Parallel)
        if n.policy is ParallelPolicy.SUCCESS_ON_SELECTED:
            pol = "success_on_selected: " + ", ".join(n.selected)
        else:
            pol = n.policy.value
        if n.synchronise:
            pol += ", synchronise"
        head = f"parallel({pol}){name}"
    if not n.children:
        return [f"{head} {{}}"]
    body: list[str] = []
    for c in n.children:
        body.extend(INDENT + ln if ln else "" for ln in _node_out(c))
    return [f"{head} {{", *body, "}"]


def _has_doc(n) -> bool:
    return bool(getattr(n, "doc", ""))


def _node_out(n) -> list[str]:
    sub = _Out()
    sub.item(0, _node_lines(n), getattr(n, "doc", ""))
    return sub.lines


def value_text(v) -> str:
    """A constant value as `.bt` writes it: `true`, `20`, an enum member's name."""
    return str(v).lower() if isinstance(v, bool) else str(v)


def format_mission(m: Mission) -> str:
    """Canonical `.bt` text for `m`: top-level items in source order, canonical layout."""
    out = _Out()
    if m.name:
        leading, trailing = split_doc(m.doc)
        for d in leading:
            out.lines.append(f"# {d}".rstrip())
        out.lines.append(f"mission {m.name}" + (f"  # {trailing}" if trailing is not None else ""))
        out.blank()
    items: list[tuple[tuple[int, int], int, object]] = []
    for i, c in enumerate(m.consts):
        items.append(((c.span.line, c.span.col), 0, c))
    for e in m.enums:
        items.append(((e.span.line, e.span.col), 1, e))
    if m.blackboard or m.blackboard_doc:
        sp = m.blackboard_span if m.blackboard_span.known else (m.blackboard[0].span if m.blackboard else m.span)
        items.append(((sp.line, sp.col), 2, "blackboard"))
    env = m.environment
    if env.vars or env.update or env.assumes or env.fairs or env.doc:
        sp = env.span
        items.append(((sp.line, sp.col), 3, "environment"))
    for d in (*m.checks, *m.actions, *m.subtrees):
        items.append(((d.span.line, d.span.col), 4, d))
    if m.tree is not None:
        sp = getattr(m.tree, "span", m.span)
        items.append(((sp.line, sp.col), 5, "tree"))
    for s in m.specs:
        items.append(((s.span.line, s.span.col), 6, s))
    # unknown positions (models built in code) fall back to the canonical section order
    items.sort(key=lambda it: (it[0] if it[0][0] > 0 else (10**9, 0), it[1]))
    prev_kind, prev_multiline, prev_end = None, False, 0
    for _, kind, obj in items:
        multiline = kind in (2, 3, 5) or isinstance(obj, ActionDef) or (
            isinstance(obj, SubtreeDef) and len(_node_lines(obj.body)) > 1)
        span, doc = _span_and_doc(m, kind, obj)
        first = span.line - len(split_doc(doc)[0]) if span.known else 0
        # a blank line between different kinds and around blocks; the writer's own blank
        # lines between items of one kind are kept
        gap = span.known and prev_end > 0 and first > prev_end + 1
        if prev_kind is not None and (multiline or kind != prev_kind or prev_multiline or gap):
            out.blank()
        prev_kind, prev_multiline = kind, multiline
        prev_end = span.end_line if span.known else 0
        if kind == 0:
            out.item(0, [f"const {obj.name} = {expr(obj.expr)}"], obj.doc)
        elif kind == 1:
            out.item(0, [f"enum {obj.name} {{ {', '.join(obj.members)} }}"], obj.doc)
        elif kind == 2:
            sub = _Out()
            sub.lines.append("blackboard {")
            for v in m.blackboard:
                sub.item(1, [_var(v)], v.doc)
            sub.lines.append("}")
            out.item(0, sub.lines, m.blackboard_doc)
        elif kind == 3:
            sub = _Out()
            sub.lines.append("environment {")
            for v in env.vars:
                sub.item(1, [_var(v)], v.doc)
            if env.update:
                _block(sub, "update", env.update, 1, env.update_doc)
            for a in env.assumes:
                sub.item(1, [f"assume {a.name}: {expr(a.expr)}"], a.doc)
            for f in env.fairs:
                sub.item(1, [f"fair {f.name}: {expr(f.expr)}"], f.doc)
            sub.lines.append("}")
            out.item(0, sub.lines, env.doc)
        elif isinstance(obj, CheckDef):
            out.item(0, [f"check {obj.name}{_params(obj.params)} = {expr(obj.expr)}"], obj.doc)
        elif isinstance(obj, ActionDef):
            _action(out, obj)
        elif isinstance(obj, SubtreeDef):
            body = _node_lines(obj.body)
            body[0] = f"subtree {obj.name} = {body[0]}"
            out.item(0, body, obj.doc)
        elif kind == 5:
            lines = _node_lines(m.tree)
            lines[0] = "tree " + lines[0]
            out.item(0, lines, getattr(m.tree, "doc", ""))
        elif isinstance(obj, Spec):
            out.item(0, [_spec(obj)], obj.doc)
    if m.end_doc:
        out.blank()
        out.lines += [f"# {d}".rstrip() for d in m.end_doc.split("\n")]
    text = "\n".join(out.lines).strip("\n")
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    return text + "\n"


def _span_and_doc(m: Mission, kind: int, obj):
    if kind == 2:
        return m.blackboard_span, m.blackboard_doc
    if kind == 3:
        return m.environment.span, m.environment.doc
    if kind == 5:
        return getattr(m.tree, "span", m.span), getattr(m.tree, "doc", "")
    return obj.span, obj.doc


def _spec(s: Spec) -> str:
    init = " initially" if s.initially else ""
    return f"{s.kind.value}{init} {s.name}: {expr(s.formula)}"


def _action(out: _Out, a: ActionDef) -> None:
    head = f"action {a.name}{_params(a.params)}"
    if a.reads:
        head += " reads " + ", ".join(a.reads)
    if a.writes:
        writes = "writes " + ", ".join(a.writes)
        if a.reads and len(head) + len(writes) + 3 > WIDTH:
            head += "\n" + INDENT * 2 + writes
        else:
            head += " " + writes
    sub = _Out()
    sub.lines.extend((head + " {").split("\n"))
    for v in a.locals:
        sub.item(1, ["var " + _var(v)], v.doc)
    _stmts(sub, a.body, 1)
    if a.on_halt:
        _block(sub, "on_halt", a.on_halt, 1, a.on_halt_doc)
    sub.lines.append("}")
    out.item(0, sub.lines, a.doc)
