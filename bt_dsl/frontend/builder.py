"""Build the mission model (names as written) from lark's parse tree.

Positions come from lark's `meta` (`propagate_positions`); comments are attached here to
the outermost declaration, node, statement or spec they stand above or beside, so that
`bt-compile fmt` keeps them. Nothing of lark leaves this module.
"""

from __future__ import annotations

from dataclasses import replace

import lark
from lark import Token, Transformer, v_args

from bt_dsl.errors import BtError, Diagnostic, Span
from bt_dsl.frontend.parser import Comment, parse, too_deep
from bt_dsl.model.docs import TRAILING
from bt_dsl.model import (
    ActionDef,
    AnyValue,
    Assign,
    Assume,
    BinOp,
    Binary,
    BoolLit,
    Call,
    CheckDef,
    Composite,
    CompositeKind,
    ConstDecl,
    Decorator,
    DecoratorKind,
    EnumDecl,
    Environment,
    Exactly,
    Fair,
    Func,
    If,
    InRange,
    InSet,
    IntLit,
    Ite,
    Mission,
    Name,
    NodeAttr,
    NodeRef,
    OneOf,
    OneShotPolicy,
    Parallel,
    ParallelPolicy,
    Param,
    Ref,
    Return,
    Scope,
    Spec,
    SpecKind,
    Status,
    StatusLit,
    SubtreeDef,
    Temporal,
    TemporalOp,
    TypeExpr,
    UnOp,
    Unary,
    VarDecl,
)

#: Rules whose objects carry a `doc` (comments attach to the outermost one on a line).
DOC_RULES = {
    "header", "const_decl", "enum_decl", "blackboard", "environment", "var_decl", "assume",
    "fair", "check_def", "action_def", "local_decl", "subtree_def", "tree_def", "composite",
    "parallel", "decorator", "ref", "spec", "assign", "if_stmt", "return_stmt",
    "update_block", "on_halt",
}

_ATTR_WORDS = {"active", "status", "success", "failure", "running"}

_BINOPS = {
    "==": BinOp.EQ, "!=": BinOp.NE, "<": BinOp.LT, "<=": BinOp.LE, ">": BinOp.GT,
    ">=": BinOp.GE, "+": BinOp.ADD, "-": BinOp.SUB, "*": BinOp.MUL, "div": BinOp.DIV,
    "mod": BinOp.MOD,
}


def _assign_docs(tree: lark.Tree, comments: list[Comment]) -> dict[int, str]:
    """Map id(meta) of doc-able subtrees to their comment text.

    A comment on its own line(s) directly above an item belongs to the outermost item that
    starts on the next line; a comment after code belongs to the outermost item starting on
    that line. Comments left over (inside expressions, at the end of a block) go to the
    innermost item whose lines contain them, so that none is lost.
    """
    items: list[lark.Tree] = [
        t for t in tree.iter_subtrees_topdown() if t.data in DOC_RULES and not t.meta.empty
    ]
    first_on_line: dict[int, lark.Tree] = {}
    for t in items:
        first_on_line.setdefault(t.meta.line, t)
    by_line = {c.line: c for c in comments}
    docs: dict[int, list[str]] = {}
    claimed: set[int] = set()
    for line, t in sorted(first_on_line.items()):
        lead = []
        k = line - 1
        while k in by_line and by_line[k].own_line and k not in claimed:
            lead.append(by_line[k])
            k -= 1
        texts = [c.text for c in reversed(lead)]
        claimed.update(c.line for c in lead)
        trail = by_line.get(line)
        if trail is not None and not trail.own_line and line not in claimed:
            texts.append(TRAILING + trail.text)
            claimed.add(line)
        if texts:
            docs[id(t.meta)] = texts
    # A comment not directly above or beside an item (after a blank line, at the end of a
    # block or of the file) goes to the next item of its block, else to the innermost item
    # containing it, else to the last top-level item: never dropped.
    starts = sorted(first_on_line.items())
    top = [t for t in tree.children if isinstance(t, lark.Tree) and t in items]
    floating: dict[int, list[str]] = {}
    for c in comments:
        if c.line in claimed:
            continue
        inner = None
        for t in items:
            if t.meta.line <= c.line <= t.meta.end_line:
                inner = t  # top-down order: the last container found is the innermost
        nxt = next((t for line, t in starts if line > c.line
                    and (inner is None or t.meta.end_line <= inner.meta.end_line)), None)
        if c.own_line and nxt is not None:
            floating.setdefault(id(nxt.meta), []).append(c.text)
        elif inner is not None:
            docs.setdefault(id(inner.meta), []).append(c.text)
        elif top:
            docs.setdefault(id(top[-1].meta), []).append(c.text)
        else:  # a file of comments only: they stay with the mission (`Mission.end_doc`)
            docs.setdefault(END_DOC, []).append(c.text)
    for k, texts in floating.items():
        docs[k] = texts + docs.get(k, [])
    return {k: "\n".join(v) for k, v in docs.items()}


#: the key of `_assign_docs` for comments that belong to no item
END_DOC = -1


def _span(meta, path: str) -> Span:
    if getattr(meta, "empty", True):
        return Span(file=path)
    return Span(meta.line, meta.column, meta.end_line, meta.end_column, path)


def _tspan(tok: Token, path: str) -> Span:
    return Span(tok.line, tok.column, tok.end_line, tok.end_column, path)


@v_args(meta=True)
class _Builder(Transformer):
    def __init__(self, path: str, docs: dict[int, str]):
        super().__init__()
        self.path = path
        self.docs = docs
        self.errors: list[Diagnostic] = []

    # ---- helpers ----
    def _s(self, meta) -> Span:
        return _span(meta, self.path)

    def _doc(self, meta) -> str:
        return self.docs.get(id(meta), "")

    # ---- top level ----
    def start(self, meta, items):
        header = None
        parts: dict[str, list] = {k: [] for k in (
            "consts", "enums", "blackboard", "env", "checks", "actions", "subtrees", "trees", "specs")}
        for it in items:
            kind, value = it
            if kind == "header":
                header = value
            else:
                parts[kind].append(value)
        bb_vars, bb_doc = [], []
        for vars_, doc, _ in parts["blackboard"]:
            bb_vars.extend(vars_)
            if doc:
                bb_doc.append(doc)
        env = Environment()
        for e in parts["env"]:
            env = Environment(
                vars=env.vars + e.vars,
                update=env.update + e.update,
                assumes=env.assumes + e.assumes,
                fairs=env.fairs + e.fairs,
                doc="\n".join(d for d in (env.doc, e.doc) if d),
                update_doc="\n".join(d for d in (env.update_doc, e.update_doc) if d),
                span=env.span if env.span.known else e.span,
            )
        trees = parts["trees"]
        for extra in trees[1:]:
            self.errors.append(Diagnostic(
                "E110", "a mission has one tree", extra[1],
                "put the other tree in a 'subtree NAME = ...' and insert it by name"))
        name, doc, span = header if header else ("", "", Span(1, 1, 1, 1, self.path))
        return Mission(
            name=name,
            consts=tuple(parts["consts"]),
            enums=tuple(parts["enums"]),
            blackboard=tuple(bb_vars),
            environment=env,
            checks=tuple(parts["checks"]),
            actions=tuple(parts["actions"]),
            subtrees=tuple(parts["subtrees"]),
            tree=trees[0][0] if trees else None,
            specs=tuple(parts["specs"]),
            doc=doc,
            blackboard_doc="\n".join(bb_doc),
            blackboard_span=parts["blackboard"][0][2] if parts["blackboard"] else Span(file=self.path),
            source=self.path,
            span=span,
        )

    def header(self, meta, ch):
        return ("header", (str(ch[0]), self._doc(meta), self._s(meta)))

    def const_decl(self, meta, ch):
        return ("consts", ConstDecl(str(ch[0]), ch[1], doc=self._doc(meta), span=self._s(meta)))

    def enum_decl(self, meta, ch):
        names = [c for c in ch[1:] if isinstance(c, Token)]
        return ("enums", EnumDecl(
            str(ch[0]), tuple(str(n) for n in names), doc=self._doc(meta), span=self._s(meta),
            member_spans=tuple(_tspan(n, self.path) for n in names)))

    def blackboard(self, meta, ch):
        return ("blackboard", ([replace(v, scope=Scope.BLACKBOARD) for v in ch], self._doc(meta), self._s(meta)))

    def environment(self, meta, ch):
        vars_, update, assumes, fairs, udoc = [], [], [], [], []
        for c in ch:
            if isinstance(c, VarDecl):
                vars_.append(replace(c, scope=Scope.ENVIRONMENT))
            elif isinstance(c, Assume):
                assumes.append(c)
            elif isinstance(c, Fair):
                fairs.append(c)
            else:
                stmts, doc = c
                update.extend(stmts)
                if doc:
                    udoc.append(doc)
        return ("env", Environment(tuple(vars_), tuple(update), tuple(assumes), tuple(fairs),
                                   doc=self._doc(meta), update_doc="\n".join(udoc), span=self._s(meta)))

    def update_block(self, meta, ch):
        return (ch[0], self._doc(meta))

    def assume(self, meta, ch):
        return Assume(str(ch[0]), ch[1], doc=self._doc(meta), span=self._s(meta))

    def fair(self, meta, ch):
        return Fair(str(ch[0]), ch[1], doc=self._doc(meta), span=self._s(meta))

    def var_decl(self, meta, ch):
        name, type_expr, init = ch
        return VarDecl(str(name), Scope.BLACKBOARD, type_expr, init, doc=self._doc(meta), span=self._s(meta))

    def local_decl(self, meta, ch):
        name, type_expr, init = ch
        return VarDecl(str(name), Scope.LOCAL, type_expr, init, doc=self._doc(meta), span=self._s(meta))

    def bool_type(self, meta, ch):
        return TypeExpr("bool", span=self._s(meta))

    def int_type(self, meta, ch):
        return TypeExpr("int", lo=ch[0], hi=ch[1], span=self._s(meta))

    def named_type(self, meta, ch):
        return TypeExpr("named", name=str(ch[0]), span=self._s(meta))

    # ---- choices ----
    def exactly(self, meta, ch):
        return Exactly(ch[0], span=self._s(meta))

    def one_of(self, meta, ch):
        return OneOf(ch[0], span=self._s(meta))

    def set(self, meta, ch):
        return tuple(c for c in ch if c is not None)

    def in_range(self, meta, ch):
        return InRange(ch[0], ch[1], span=self._s(meta))

    def any_value(self, meta, ch):
        return AnyValue(span=self._s(meta))

    # ---- leaves ----
    def params(self, meta, ch):
        return tuple(c for c in ch if c is not None)

    def param(self, meta, ch):
        return Param(str(ch[0]), ch[1], span=self._s(meta))

    def check_def(self, meta, ch):
        name, params, expr = ch
        return ("checks", CheckDef(str(name), params or (), expr, doc=self._doc(meta), span=self._s(meta)))

    def reads(self, meta, ch):
        return tuple(ch)

    def writes(self, meta, ch):
        return tuple(ch)

    def action_def(self, meta, ch):
        name, params, reads, writes, *items = ch
        locals_, body, on_halt, halt_doc = [], [], [], ""
        for it in items:
            if isinstance(it, VarDecl):
                locals_.append(it)
            elif isinstance(it, tuple) and it and it[0] == "on_halt":
                if on_halt:
                    self.errors.append(Diagnostic(
                        "E111", f"action '{name}' has more than one on_halt block", it[3],
                        "merge the statements into one on_halt block"))
                on_halt.extend(it[1])
                halt_doc = it[2]
            else:
                body.append(it)
        name_spans = tuple(
            (str(t), _tspan(t, self.path)) for t in (*(reads or ()), *(writes or ()))
        )
        return ("actions", ActionDef(
            str(name), params or (), tuple(str(r) for r in reads or ()),
            tuple(str(w) for w in writes or ()), tuple(locals_), tuple(body), tuple(on_halt),
            on_halt_doc=halt_doc, doc=self._doc(meta), span=self._s(meta), name_spans=name_spans))

    def on_halt(self, meta, ch):
        return ("on_halt", ch[0], self._doc(meta), self._s(meta))

    # ---- statements ----
    def block(self, meta, ch):
        return tuple(ch)

    def assign(self, meta, ch):
        return Assign(str(ch[0]), ch[1], doc=self._doc(meta), span=self._s(meta))

    def if_stmt(self, meta, ch):
        cond, body, *rest = ch
        branches = [(cond, body)]
        orelse: tuple = ()
        for r in rest:
            if r is None:
                continue
            if r[0] == "elif":
                branches.append((r[1], r[2]))
            else:
                orelse = r[1]
        return If(tuple(branches), orelse, doc=self._doc(meta), span=self._s(meta))

    def elif_clause(self, meta, ch):
        return ("elif", ch[0], ch[1])

    def else_clause(self, meta, ch):
        return ("else", ch[0])

    def return_stmt(self, meta, ch):
        return Return(tuple(ch), doc=self._doc(meta), span=self._s(meta))

    def status(self, meta, ch):
        return Status(str(ch[0]))

    # ---- tree ----
    def subtree_def(self, meta, ch):
        # the printer writes the body's comments with the definition's (one item on the page)
        body = ch[1]
        doc = "\n".join(d for d in (self._doc(meta), body.doc) if d)
        return ("subtrees", SubtreeDef(str(ch[0]), replace(body, doc=""), doc=doc, span=self._s(meta)))

    def tree_def(self, meta, ch):
        # comments above or beside `tree` belong to the root node, which the printer writes
        node = ch[0]
        doc = "\n".join(d for d in (self._doc(meta), node.doc) if d)
        return ("trees", (replace(node, doc=doc), self._s(meta)))

    def composite_kind(self, meta, ch):
        return CompositeKind.SEQUENCE if str(ch[0]) == "sequence" else CompositeKind.SELECTOR

    def composite(self, meta, ch):
        kind, memory_tok, name, *children = ch
        memory = False
        if memory_tok is None:
            self.errors.append(Diagnostic(
                "E103", f"{kind.value} without a memory flag", self._s(meta),
                f"say how it resumes: '{kind.value}(memory)' resumes at the running child, "
                f"'{kind.value}(reactive)' restarts from the first child every tick"))
        elif str(memory_tok) not in ("memory", "reactive"):
            self.errors.append(Diagnostic(
                "E103", f"'{memory_tok}' is not a memory flag", _tspan(memory_tok, self.path),
                f"write '{kind.value}(memory)' or '{kind.value}(reactive)'"))
        else:
            memory = str(memory_tok) == "memory"
        return Composite(kind, memory, tuple(children), name=str(name) if name else "",
                         named=name is not None, doc=self._doc(meta), span=self._s(meta))

    def policy(self, meta, ch):
        """`NAME [: NAME] (, NAME)*` checked here: the grammar leaves these words to us."""
        words = [c for c in ch if c is not None]
        head, rest = words[0], words[1:]
        sync = bool(rest) and str(rest[-1]) in ("synchronise", "synchronize")
        if sync:
            rest = rest[:-1]
        policies = {p.value: p for p in ParallelPolicy}
        policy = policies.get(str(head))
        if policy is None:
            self.errors.append(Diagnostic(
                "E117", f"unknown parallel policy '{head}'", _tspan(head, self.path),
                "write 'parallel(success_on_all)', 'parallel(success_on_one)' or "
                "'parallel(success_on_selected: a, b)', each optionally with ', synchronise'"))
            policy = ParallelPolicy.SUCCESS_ON_ALL
        if policy is ParallelPolicy.SUCCESS_ON_SELECTED:
            return (policy, sync, tuple(str(n) for n in rest), tuple(_tspan(n, self.path) for n in rest))
        if rest:
            self.errors.append(Diagnostic(
                "E117", f"'{rest[0]}' is not an option of {policy.value}", _tspan(rest[0], self.path),
                "the only option is ', synchronise'" if policy is ParallelPolicy.SUCCESS_ON_ALL
                else f"{policy.value} takes no options"))
        if sync and policy is ParallelPolicy.SUCCESS_ON_ONE:
            self.errors.append(Diagnostic(
                "E117", "success_on_one does not synchronise", _tspan(words[-1], self.path),
                "py_trees' SuccessOnOne has no synchronise option; remove it"))
            sync = False
        return (policy, sync, (), ())

    def parallel(self, meta, ch):
        _kw, (policy, sync, selected, sel_spans), name, *children = ch
        return Parallel(policy, sync, tuple(children), selected, name=str(name) if name else "",
                        named=name is not None, doc=self._doc(meta), span=self._s(meta),
                        selected_spans=sel_spans)

    def decorator_kind(self, meta, ch):
        return DecoratorKind(str(ch[0]))

    def deco_arg(self, meta, ch):
        arg = ch[0]
        if isinstance(arg, Name) and len(arg.parts) == 1 and arg.parts[0] in ("on_success", "on_completion"):
            return OneShotPolicy(arg.parts[0])
        return arg

    def decorator(self, meta, ch):
        kind, arg, name, child = ch
        count = arg if arg is not None and not isinstance(arg, OneShotPolicy) else None
        policy = arg if isinstance(arg, OneShotPolicy) else None
        return Decorator(kind, child, count=count, policy=policy, name=str(name) if name else "",
                         named=name is not None, doc=self._doc(meta), span=self._s(meta))

    def ref_args(self, meta, ch):
        return tuple(c for c in ch if c is not None)

    def ref(self, meta, ch):
        name, args, alias = ch
        return Ref(str(name), args or (), alias=str(alias) if alias else "",
                   has_parens=args is not None, doc=self._doc(meta), span=self._s(meta))

    # ---- specs ----
    def spec_kind(self, meta, ch):
        return SpecKind(str(ch[0]))

    def spec(self, meta, ch):
        kind, first, second, formula = ch
        initially = second is not None
        name = second if initially else first
        if initially and str(first) != "initially":
            self.errors.append(Diagnostic(
                "E001", f"unexpected name '{second}': expected ':'", _tspan(second, self.path),
                f"a spec is '{kind.value} NAME: formula'; only 'initially' may come before the name"))
        return ("specs", Spec(kind, str(name), formula, initially=initially,
                              doc=self._doc(meta), span=self._s(meta)))

    # ---- expressions ----
    def ite(self, meta, ch):
        return Ite(ch[0], ch[1], ch[2], span=self._s(meta))

    def iff(self, meta, ch):
        return Binary(BinOp.IFF, ch[0], ch[1], span=self._s(meta))

    def implies(self, meta, ch):
        return Binary(BinOp.IMPLIES, ch[0], ch[1], span=self._s(meta))

    def until(self, meta, ch):
        return Temporal(TemporalOp(ch[1]), (ch[0], ch[2]), span=self._s(meta))

    def until_op(self, meta, ch):
        return str(ch[0])

    def or_expr(self, meta, ch):
        return Binary(BinOp.OR, ch[0], ch[1], span=self._s(meta))

    def and_expr(self, meta, ch):
        return Binary(BinOp.AND, ch[0], ch[1], span=self._s(meta))

    def not_(self, meta, ch):
        return Unary(UnOp.NOT, ch[0], span=self._s(meta))

    def temporal_op(self, meta, ch):
        return TemporalOp(str(ch[0]))

    def temporal_unary(self, meta, ch):
        return Temporal(ch[0], (ch[1],), span=self._s(meta))

    def cmp_op(self, meta, ch):
        return _BINOPS[str(ch[0])]

    add_op = cmp_op
    mul_op = cmp_op

    def compare(self, meta, ch):
        return Binary(ch[1], ch[0], ch[2], span=self._s(meta))

    arith = compare

    def in_set(self, meta, ch):
        return InSet(ch[0], ch[1], span=self._s(meta))

    def neg(self, meta, ch):
        if isinstance(ch[0], IntLit) and ch[0].value >= 0:
            return IntLit(-ch[0].value, span=self._s(meta))
        return Unary(UnOp.NEG, ch[0], span=self._s(meta))

    def int_lit(self, meta, ch):
        return IntLit(int(ch[0]), span=self._s(meta))

    def true_lit(self, meta, ch):
        return BoolLit(True, span=self._s(meta))

    def false_lit(self, meta, ch):
        return BoolLit(False, span=self._s(meta))

    def status_lit(self, meta, ch):
        return StatusLit(ch[0], span=self._s(meta))

    def dotted(self, meta, ch):
        parts = tuple(str(c) for c in ch)
        if len(ch) > 1 and parts[-1] in _ATTR_WORDS:
            return NodeRef(parts[:-1], NodeAttr(parts[-1]), span=self._s(meta))
        for c in ch[1:-1]:
            if str(c) in _ATTR_WORDS:
                self.errors.append(Diagnostic(
                    "E112", f"'{c}' can only end a node reference ('node.{c}')",
                    _tspan(c, self.path), "write 'node.active', 'node.success', ... last"))
        return Name(parts, span=self._s(meta))

    def func(self, meta, ch):
        return Func(str(ch[0]))

    def call(self, meta, ch):
        return Call(ch[0], tuple(ch[1:]), span=self._s(meta))

    def ctl_until(self, meta, ch):
        quant_tok, inner = ch
        quant = str(quant_tok)
        if quant not in ("A", "E"):
            self.errors.append(Diagnostic(
                "E113", f"'{quant} [ ... ]' is not a CTL operator", _tspan(quant_tok, self.path),
                "CTL's until is written A [p U q] or E [p U q]"))
            return inner
        if not isinstance(inner, Temporal) or inner.op is not TemporalOp.U:
            self.errors.append(Diagnostic(
                "E113", f"'{quant} [ ... ]' must hold an until: '{quant} [p U q]'", self._s(meta),
                "CTL has A [p U q] and E [p U q]; R and W are LTL only"))
            return inner
        op = TemporalOp.AU if quant == "A" else TemporalOp.EU
        return Temporal(op, inner.args, span=self._s(meta))


def build(text: str, path: str = "<input>") -> Mission:
    """Parse `.bt` text into a mission with names as written (no resolution yet)."""
    tree, comments = parse(text, path)
    docs = _assign_docs(tree, comments)
    builder = _Builder(path, docs)
    try:
        mission = builder.transform(tree)
    except (RecursionError, lark.exceptions.VisitError) as exc:
        if isinstance(exc, lark.exceptions.VisitError) and not isinstance(exc.orig_exc, RecursionError):
            raise
        raise BtError([too_deep(text, path)], text) from None
    if builder.errors:
        raise BtError(builder.errors, text)
    if END_DOC in docs:
        mission = replace(mission, end_doc=docs[END_DOC])
    return mission
