"""Name resolution and type checking: every `Name` replaced by what it denotes, every
expression given its type, constants evaluated, choice labels assigned.

Diagnostics are collected, never raised: the pass returns the best model it can build and
every problem it found, so that a user sees all their mistakes at once.
"""

from __future__ import annotations

import difflib
import enum
from dataclasses import dataclass, field, replace

from bt_dsl.errors import Diagnostic, SemanticRuntimeError, Severity, Span
from bt_dsl.model import (
    BOOL,
    STATUS,
    ActionDef,
    Assign,
    BinOp,
    Binary,
    BoolLit,
    BoolType,
    Call,
    CheckDef,
    ConstDecl,
    ConstRef,
    EnumLit,
    EnumType,
    Environment,
    Exactly,
    Expr,
    Func,
    If,
    InRange,
    InSet,
    IntLit,
    IntType,
    Ite,
    Mission,
    Name,
    NodeAttr,
    NodeRef,
    OneOf,
    Param,
    ParamRef,
    Return,
    Scope,
    Spec,
    SpecKind,
    StatusLit,
    StatusType,
    Temporal,
    Type,
    TypeExpr,
    UnOp,
    Unary,
    VarDecl,
    VarRef,
    same_kind,
)
from bt_dsl.model.evaluate import ConstFrame, evaluate
from bt_dsl.model.printer import value_text


class Ctx(enum.Enum):
    """Where an expression stands; decides which names and operators it may use."""

    CONST = "a constant expression"
    ENV_UPDATE = "the environment update"
    ASSUME = "an assume"
    FAIR = "a fairness constraint"
    CHECK = "a check"
    ACTION = "an action"
    INVARIANT = "an invariant"
    LTL = "an ltl spec"
    CTL = "a ctl spec"


_SPEC_CTX = {SpecKind.INVARIANT: Ctx.INVARIANT, SpecKind.LTL: Ctx.LTL, SpecKind.CTL: Ctx.CTL}


@dataclass
class Scope_:
    """The names visible to one expression."""

    ctx: Ctx
    params: dict[str, Param] = field(default_factory=dict)
    locals: dict[str, VarDecl] = field(default_factory=dict)
    #: for actions: the variables it declared it reads or writes (None: no restriction)
    readable: set[str] | None = None
    action: str = ""
    #: variables read while resolving (for the unused / never-written checks)
    reads: set[str] = field(default_factory=set)


def _did_you_mean(name: str, candidates) -> str:
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.7)
    return f"did you mean '{close[0]}'?" if close else ""


def widen(a: Type | None, b: Type | None) -> Type | None:
    if isinstance(a, IntType) and isinstance(b, IntType):
        return IntType(min(a.lo, b.lo), max(a.hi, b.hi))
    return a if a is not None else b


def _interval(op: BinOp, a: IntType, b: IntType) -> IntType:
    if op is BinOp.ADD:
        return IntType(a.lo + b.lo, a.hi + b.hi)
    if op is BinOp.SUB:
        return IntType(a.lo - b.hi, a.hi - b.lo)
    if op is BinOp.MUL:
        c = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi]
        return IntType(min(c), max(c))
    if op is BinOp.DIV:
        m = max(abs(a.lo), abs(a.hi))
        return IntType(-m, m)
    # mod: |a mod b| < |b| and the sign follows a
    m = max(abs(b.lo), abs(b.hi), 1) - 1
    return IntType(-m if a.lo < 0 else 0, m if a.hi > 0 else 0)


class Resolver:
    def __init__(self, mission: Mission, overrides: "dict[str, ConstOverride] | None" = None):
        self.m = mission
        self.overrides = dict(overrides or {})
        self.diags: list[Diagnostic] = []
        self.consts: dict[str, ConstDecl] = {}
        self.enums: dict[str, EnumType] = {}
        self.member_of: dict[str, list[str]] = {}
        self.vars: dict[str, VarDecl] = {}
        self.global_names: dict[str, Span] = {}
        self.reads_by_anyone: set[str] = set()
        self.declared_variables = {v.name for v in (*mission.blackboard, *mission.environment.vars)}

    # ---- diagnostics ----
    def error(self, code: str, msg: str, span: Span, hint: str = "") -> None:
        self.diags.append(Diagnostic(code, msg, span, hint))

    def warn(self, code: str, msg: str, span: Span, hint: str = "") -> None:
        self.diags.append(Diagnostic(code, msg, span, hint, Severity.WARNING))

    def declare(self, name: str, span: Span, what: str) -> bool:
        if name in self.global_names:
            prev = self.global_names[name]
            self.error("E101", f"'{name}' is declared twice", span,
                       f"the first {what if False else 'declaration'} is at line {prev.line}; rename one")
            return False
        self.global_names[name] = span
        return True

    # ---- entry ----
    def run(self) -> Mission:
        m = self.m
        # enum types first: a constant may be an enum member (`const START = Phase.search`)
        for e in m.enums:
            seen: set[str] = set()
            for member, sp in zip(e.members, e.member_spans or [e.span] * len(e.members)):
                if member in seen:
                    self.error("E101", f"enum '{e.name}' lists '{member}' twice", sp, "remove one")
                seen.add(member)
                owners = self.member_of.setdefault(member, [])
                if e.name not in owners:  # a repeated member is E101 above, not E105 later
                    owners.append(e.name)
            self.enums.setdefault(e.name, EnumType(e.name, tuple(dict.fromkeys(e.members)), span=e.span))
        consts = tuple(self.resolve_const(c) for c in m.consts)
        self.check_overrides_used()
        for e in m.enums:
            self.declare(e.name, e.span, "enum")
        bb = tuple(self.resolve_var(v) for v in m.blackboard)
        env_vars = tuple(self.resolve_var(v) for v in m.environment.vars)
        for v in (*bb, *env_vars):
            self.vars.setdefault(v.name, v)
        env = self.resolve_environment(m.environment, env_vars)
        checks = []
        for c in m.checks:
            if self.declare(c.name, c.span, "check"):
                pass
            checks.append(self.resolve_check(c))
        actions = []
        for a in m.actions:
            self.declare(a.name, a.span, "action")
            actions.append(self.resolve_action(a))
        for s in m.subtrees:
            self.declare(s.name, s.span, "subtree")
        specs = []
        spec_names: dict[str, Span] = {}
        for s in m.specs:
            if s.name in spec_names:
                self.error("E101", f"spec '{s.name}' is declared twice", s.span,
                           f"the first is at line {spec_names[s.name].line}; rename one")
            spec_names[s.name] = s.span
            specs.append(self.resolve_spec(s))
        for a in env.assumes:
            if a.name in spec_names:
                self.error("E101", f"'{a.name}' names a spec and an assume", a.span, "rename one")
        return replace(m, consts=consts, blackboard=bb, environment=env, checks=tuple(checks),
                       actions=tuple(actions), specs=tuple(specs))

    # ---- declarations ----
    def resolve_const(self, c: ConstDecl) -> ConstDecl:
        expr, t = self.expr(c.expr, Scope_(Ctx.CONST))
        value = self.const_value(expr)
        if value is None:
            value = 0
        file_value = None
        if c.name in self.overrides:
            given = self.resolve_override(c, t, value)
            if given is not None:
                file_value, (expr, t, value) = value, given
        if isinstance(t, IntType):
            t = IntType(int(value), int(value))
        decl = replace(c, expr=expr, value=value, type=t, file_value=file_value)
        if self.declare(c.name, c.span, "constant"):
            self.consts[c.name] = decl
        return decl

    def resolve_override(self, c: ConstDecl, file_type: Type, file_value):
        """The compile-time value of `c` (`-D NAME=VALUE`): (expr, type, value), or None
        after an error. The value must have the kind of the file's (an int for an int, a
        member of the same enum, ...): the rest of the mission was written for that kind."""
        o = self.overrides[c.name]
        before = len(self.diags)
        expr, t = self.expr(o.expr, Scope_(Ctx.CONST))
        value = self.const_value(expr)
        if len(self.diags) > before or value is None:
            for d in self.diags[before:]:  # positioned in the -D text: say so, at the constant
                self.diags[self.diags.index(d)] = Diagnostic(
                    "E153", f"{o.option}: {d.message}", c.span,
                    f"a value is an integer, true/false, an enum member or an expression of the "
                    f"constants declared before {c.name}")
            if len(self.diags) == before:
                self.error("E153", f"{o.option}: not a constant value", c.span,
                           "use literals and 'const' names only")
            return None
        if _kind_of(t) != _kind_of(file_type):
            self.error("E153", f"{o.option}: '{c.name}' is {_kind_of(file_type)} in the file "
                       f"({c.name} = {value_text(file_value)}), not {_kind_of(t)}", c.span,
                       f"give {_kind_of(file_type)}")
            return None
        return replace(expr, span=c.expr.span), t, value

    def check_overrides_used(self) -> None:
        names = [c.name for c in self.m.consts]
        for name, o in self.overrides.items():
            if name not in names:
                self.error("E152", f"{o.option}: the mission has no constant '{name}'", Span(file=self.m.source),
                           _did_you_mean(name, names) or
                           (f"its constants: {', '.join(names)}" if names else "the mission declares no 'const'"))

    def const_value(self, e: Expr):
        try:
            return evaluate(e, ConstFrame())
        except LookupError:
            if not self.reported_within(e.span, ("E150", "E102", "E131")):
                self.error("E150", "this must be a constant expression", e.span,
                           "use literals and 'const' names only")
        except SemanticRuntimeError as exc:
            if not self.reported_within(e.span, ("E151",)):
                self.error("E151", str(exc), e.span, "")
        except (TypeError, ValueError):
            pass  # a type error was already reported
        return None

    def reported_within(self, span: Span, codes: tuple[str, ...]) -> bool:
        """Whether a diagnostic with one of `codes` was already given inside `span`."""
        lo, hi = (span.line, span.col), (span.end_line, span.end_col)
        return any(d.code in codes and lo <= (d.span.line, d.span.col) and
                   (d.span.end_line, d.span.end_col) <= hi for d in self.diags)

    def resolve_type(self, te: TypeExpr) -> Type | None:
        if te.kind == "bool":
            return BoolType(span=te.span)
        if te.kind == "int":
            lo_e, lo_t = self.expr(te.lo, Scope_(Ctx.CONST))
            hi_e, hi_t = self.expr(te.hi, Scope_(Ctx.CONST))
            lo, hi = self.const_value(lo_e), self.const_value(hi_e)
            for e, t in ((lo_e, lo_t), (hi_e, hi_t)):
                if t is not None and not isinstance(t, IntType):
                    self.error("E140", f"a range bound must be an integer, not {t}", e.span)
            if not isinstance(lo, int) or not isinstance(hi, int) or isinstance(lo, bool) or isinstance(hi, bool):
                return IntType(0, 0, span=te.span)
            if lo > hi:
                self.error("E107", f"empty range {lo}..{hi}", te.span, "write the smaller bound first")
                return IntType(hi, lo, span=te.span)
            return IntType(lo, hi, span=te.span)
        if te.name in self.enums:
            return replace(self.enums[te.name], span=te.span)
        if te.name in ("int", "integer", "boolean"):
            hint = "write 'int LO..HI' (integers are bounded) or 'bool'"
        else:
            hint = _did_you_mean(te.name, self.enums) or "declare it with 'enum NAME { a, b }'"
        self.error("E102", f"unknown type '{te.name}'", te.span, hint)
        return None  # no type: what reads it is not checked again (one mistake, one diagnostic)

    def resolve_var(self, v: VarDecl, scope: Scope_ | None = None) -> VarDecl:
        if v.scope is not Scope.LOCAL:
            self.declare(v.name, v.span, "variable")
        t = self.resolve_type(v.type_expr)
        init = None
        if v.init is not None:
            init = self.choice(v.init, t, scope or Scope_(Ctx.CONST), v.name, const=True)
        return replace(v, type=t, init=init)

    def choice(self, c, target: Type, scope: Scope_, what: str, const: bool = False):
        """Type-check a right-hand side against the target's type; constant parts checked."""
        if isinstance(c, Exactly):
            e, t = self.expr(c.expr, scope)
            self.expect_assignable(e, t, target, what)
            if const or self.is_constant(e):
                self.check_constant_in_range(e, target, what)
            return replace(c, expr=e)
        if isinstance(c, OneOf):
            items = []
            for item in c.items:
                e, t = self.expr(item, scope)
                self.expect_assignable(e, t, target, what)
                if self.is_constant(e):
                    self.check_constant_in_range(e, target, what)
                items.append(e)
            if not items:
                self.error("E141", "an empty choice '{}' has no value to take", c.span,
                           "list at least one value")
            return replace(c, items=tuple(items))
        if isinstance(c, InRange):
            if not isinstance(target, IntType):
                self.error("E140", f"a range choice needs an integer target, '{what}' is {target}", c.span)
            lo, _ = self.expr(c.lo, scope)
            hi, _ = self.expr(c.hi, scope)
            for e in (lo, hi):
                if self.is_constant(e) and isinstance(target, IntType):
                    self.check_constant_in_range(e, target, what)
            if self.is_constant(lo) and self.is_constant(hi):
                try:
                    a, b = evaluate(lo, ConstFrame()), evaluate(hi, ConstFrame())
                except (LookupError, SemanticRuntimeError, TypeError, ValueError):
                    a = b = None
                if isinstance(a, int) and isinstance(b, int) and a > b:
                    self.error("E107", f"empty range {a}..{b}: the choice has no value to take",
                               c.span, "write the smaller bound first")
            return replace(c, lo=lo, hi=hi)
        return c

    def is_constant(self, e: Expr) -> bool:
        from bt_dsl.model.expr import walk

        return all(not isinstance(x, (VarRef, ParamRef, NodeRef, Name)) for x in walk(e))

    def check_constant_in_range(self, e: Expr, target: Type, what: str) -> None:
        if not isinstance(target, IntType) or not isinstance(e.type, IntType):
            return
        try:
            v = evaluate(e, ConstFrame())
        except (LookupError, SemanticRuntimeError, TypeError, ValueError):
            return
        if isinstance(v, int) and not target.contains(v):
            self.error("E106", f"{v} is outside the range {target.lo}..{target.hi} of '{what}'",
                       e.span, f"use a value in {target.lo}..{target.hi} or widen the declared range")

    def expect_assignable(self, e: Expr, t: Type | None, target: Type | None, what: str) -> None:
        if t is None or target is None:
            return
        if not same_kind(t, target):
            self.error("E140", f"'{what}' is {target} but this value is {t}", e.span,
                       _type_hint(target))

    # ---- environment ----
    def resolve_environment(self, env: Environment, env_vars: tuple[VarDecl, ...]) -> Environment:
        scope = Scope_(Ctx.ENV_UPDATE)
        update = self.stmts(env.update, scope, labels={}, writable={v.name for v in env_vars},
                            env_update=True)
        self.reads_by_anyone |= scope.reads
        assumes = []
        names: dict[str, Span] = {}
        for a in env.assumes:
            if a.name in names:
                self.error("E101", f"assume '{a.name}' is declared twice", a.span, "rename one")
            names[a.name] = a.span
            sc = Scope_(Ctx.ASSUME)
            e, t = self.expr(a.expr, sc)
            self.expect_bool(e, t)
            self.reads_by_anyone |= sc.reads
            assumes.append(replace(a, expr=e))
        fairs = []
        for f in env.fairs:
            if f.name in names:
                self.error("E101", f"'{f.name}' is declared twice", f.span, "rename one")
            names[f.name] = f.span
            sc = Scope_(Ctx.FAIR)
            e, t = self.expr(f.expr, sc)
            self.expect_bool(e, t)
            self.reads_by_anyone |= sc.reads
            fairs.append(replace(f, expr=e))
        return replace(env, vars=env_vars, update=update, assumes=tuple(assumes), fairs=tuple(fairs))

    # ---- leaves ----
    def params(self, params: tuple[Param, ...]) -> dict[str, Param]:
        out: dict[str, Param] = {}
        for p in params:
            key = p.name
            if p.name in out:
                self.error("E101", f"parameter '{p.name}' is declared twice", p.span, "rename one")
                # kept under a name nothing can refer to, so that the arity stays as written
                key = f"{p.name}#{sum(1 for q in out if q.split('#')[0] == p.name) + 1}"
            out[key] = replace(p, type=self.resolve_type(p.type_expr))
        return out

    def resolve_check(self, c: CheckDef) -> CheckDef:
        params = self.params(c.params)
        scope = Scope_(Ctx.CHECK, params=params)
        e, t = self.expr(c.expr, scope)
        self.expect_bool(e, t)
        self.reads_by_anyone |= scope.reads
        return replace(c, params=tuple(params.values()), expr=e)

    def resolve_action(self, a: ActionDef) -> ActionDef:
        params = self.params(a.params)
        spans = dict(a.name_spans)
        for n in (*a.reads, *a.writes):
            if n not in self.vars:
                self.error("E102", f"action '{a.name}' declares unknown variable '{n}'",
                           spans.get(n, a.span), _did_you_mean(n, self.vars))
        for n in a.writes:
            v = self.vars.get(n)
            if v is not None and v.scope is Scope.ENVIRONMENT:
                self.error("E122", f"action '{a.name}' writes environment variable '{n}'",
                           spans.get(n, a.span),
                           "the environment model alone sets environment variables; "
                           "copy the value into a blackboard variable and write that")
        locals_: dict[str, VarDecl] = {}
        scope = Scope_(Ctx.ACTION, params=params, locals=locals_,
                       readable=set(a.reads) | set(a.writes), action=a.name)
        resolved_locals = []
        for v in a.locals:
            if v.name in locals_ or v.name in params:
                self.error("E101", f"'{v.name}' is declared twice in action '{a.name}'", v.span, "rename one")
            if v.name in self.vars:
                self.warn("W205", f"local '{v.name}' hides the variable of the same name", v.span,
                          "rename the local")
            rv = self.resolve_var(v, Scope_(Ctx.CONST))
            resolved_locals.append(rv)
            locals_[v.name] = rv
        writable = {n for n in a.writes if n in self.vars} | set(locals_)
        labels: dict[str, int] = {}
        body = self.stmts(a.body, scope, labels, writable)
        self.check_returns(a, body)
        halt = self.stmts(a.on_halt, scope, {}, writable, on_halt=True)
        self.reads_by_anyone |= scope.reads
        return replace(a, params=tuple(params.values()), locals=tuple(resolved_locals), body=body,
                       on_halt=halt)

    def check_returns(self, a: ActionDef, body) -> None:
        def ends(stmts) -> bool:
            for i, s in enumerate(stmts):
                done = isinstance(s, Return)
                if isinstance(s, If):
                    # every branch is examined (for dead code in it) before deciding
                    branches_end = [ends(b) for _, b in s.branches]
                    done = bool(s.orelse) and ends(s.orelse) and all(branches_end)
                if done:
                    if i + 1 < len(stmts):
                        self.error("E126", "this statement can never run: every path before it returns",
                                   stmts[i + 1].span, "move it before the return or delete it")
                    return True
            return False

        if not ends(body):
            self.error("E125", f"action '{a.name}' can finish a tick without a status", a.span,
                       "end every path of the body with 'return success', 'return failure', "
                       "'return running' or a set such as 'return success | running'")

    def resolve_spec(self, s: Spec) -> Spec:
        sc = Scope_(_SPEC_CTX[s.kind])
        e, t = self.expr(s.formula, sc)
        self.expect_bool(e, t)
        self.reads_by_anyone |= sc.reads
        if s.initially and s.kind is not SpecKind.INVARIANT:
            self.error("E134", "'initially' applies to invariants only", s.span,
                       "LTL and CTL specs are already evaluated from the initial state")
        return replace(s, formula=e)

    # ---- statements ----
    def stmts(self, stmts, scope: Scope_, labels: dict[str, int], writable: set[str],
              on_halt: bool = False, env_update: bool = False):
        out = []
        for s in stmts:
            if isinstance(s, Assign):
                out.append(self.assign(s, scope, labels, writable, on_halt, env_update))
            elif isinstance(s, If):
                branches = []
                for cond, body in s.branches:
                    e, t = self.expr(cond, scope)
                    self.expect_bool(e, t)
                    branches.append((e, self.stmts(body, scope, labels, writable, on_halt, env_update)))
                orelse = self.stmts(s.orelse, scope, labels, writable, on_halt, env_update)
                out.append(replace(s, branches=tuple(branches), orelse=orelse))
            elif isinstance(s, Return):
                if on_halt or env_update:
                    where = "on_halt" if on_halt else "the environment update"
                    self.error("E127", f"'return' is not allowed in {where}", s.span,
                               "only an action's body returns a status")
                out.append(replace(s, label=self.label("status", labels) if s.nondeterministic else ""))
        return tuple(out)

    def label(self, base: str, labels: dict[str, int]) -> str:
        n = labels.get(base, 0) + 1
        labels[base] = n
        return base if n == 1 else f"{base}.{n}"

    def assign(self, s: Assign, scope: Scope_, labels, writable, on_halt, env_update) -> Assign:
        target = scope.locals.get(s.target) or self.vars.get(s.target)
        if target is None:
            self.error("E102", f"unknown variable '{s.target}'", s.span,
                       _did_you_mean(s.target, {*self.vars, *scope.locals}))
            return s
        kind = target.scope
        if env_update:
            if kind is not Scope.ENVIRONMENT:
                self.error("E120", f"the environment update writes blackboard variable '{s.target}'",
                           s.span, "the environment update sets environment variables only; "
                                   "actions write the blackboard")
        elif kind is Scope.ENVIRONMENT:
            self.error("E122", f"action '{scope.action}' writes environment variable '{s.target}'",
                       s.span, "the environment model alone sets environment variables")
        elif s.target not in writable:
            self.error("E123", f"action '{scope.action}' writes '{s.target}' but does not declare it",
                       s.span, f"add it to the action's 'writes' list: 'writes {s.target}'")
        value = self.choice(s.value, target.type or BOOL, scope, s.target)
        if not isinstance(value, Exactly):
            if on_halt:
                self.error("E128", "on_halt must be deterministic", s.span,
                           "assign a single value; halting is not a decision point")
            value = replace(value, label=self.label(s.target, labels))
        return replace(s, value=value, scope=kind)

    # ---- expressions ----
    def expect_bool(self, e: Expr, t: Type | None) -> None:
        if t is not None and not isinstance(t, BoolType):
            self.error("E140", f"expected a condition (bool), found {t}", e.span,
                       "compare it: 'x > 0', 'phase == search'")

    def expr(self, e: Expr, scope: Scope_) -> tuple[Expr, Type | None]:
        """Resolve and type `e`; returns the new expression and its type (None on error)."""
        r = self._expr(e, scope)
        return r, r.type

    def _expr(self, e: Expr, sc: Scope_) -> Expr:
        if isinstance(e, BoolLit):
            return replace(e, type=BOOL)
        if isinstance(e, IntLit):
            return replace(e, type=IntType(e.value, e.value))
        if isinstance(e, StatusLit):
            if sc.ctx not in (Ctx.INVARIANT, Ctx.LTL, Ctx.CTL, Ctx.FAIR):
                self.error("E131", f"status '{e.value.value}' can only be compared with a node's status in specs",
                           e.span, "in actions, use 'return' to give a status")
            return replace(e, type=STATUS)
        if isinstance(e, Name):
            return self.name(e, sc)
        if isinstance(e, NodeRef):
            if sc.ctx not in (Ctx.INVARIANT, Ctx.LTL, Ctx.CTL, Ctx.FAIR):
                self.error("E131", f"'{'.'.join(e.written)}.{e.attr.value}' reads a node's status, "
                           f"which only specs and fairness constraints may do", e.span,
                           "leaves communicate through blackboard variables")
            return replace(e, type=STATUS if e.attr is NodeAttr.STATUS else BOOL)
        if isinstance(e, Unary):
            a = self._expr(e.arg, sc)
            if e.op is UnOp.NOT:
                self.expect_bool(a, a.type)
                return replace(e, arg=a, type=BOOL)
            self.expect_int(a)
            t = a.type if isinstance(a.type, IntType) else IntType(0, 0)
            return replace(e, arg=a, type=IntType(-t.hi, -t.lo))
        if isinstance(e, Binary):
            return self.binary(e, sc)
        if isinstance(e, Ite):
            c = self._expr(e.cond, sc)
            self.expect_bool(c, c.type)
            a, b = self._expr(e.then, sc), self._expr(e.other, sc)
            if a.type is not None and b.type is not None and not same_kind(a.type, b.type):
                self.error("E140", f"the two branches differ in type: {a.type} and {b.type}", e.span)
            return replace(e, cond=c, then=a, other=b, type=widen(a.type, b.type))
        if isinstance(e, InSet):
            x = self._expr(e.elem, sc)
            items = tuple(self._expr(i, sc) for i in e.items)
            for i in items:
                if x.type is not None and i.type is not None and not same_kind(x.type, i.type):
                    self.error("E140", f"{i.type} value in a set tested against {x.type}", i.span)
            if not items:
                self.error("E141", "membership in an empty set is always false", e.span, "list values")
            return replace(e, elem=x, items=items, type=BOOL)
        if isinstance(e, Call):
            args = tuple(self._expr(a, sc) for a in e.args)
            if e.func is Func.COUNT:
                for a in args:
                    self.expect_bool(a, a.type)
                return replace(e, args=args, type=IntType(0, len(args)))
            for a in args:
                self.expect_int(a)
            ts = [a.type for a in args if isinstance(a.type, IntType)] or [IntType(0, 0)]
            if e.func is Func.ABS:
                if len(args) != 1:
                    self.error("E108", f"abs takes 1 argument, not {len(args)}", e.span)
                t = ts[0]
                hi = max(abs(t.lo), abs(t.hi))
                lo = 0 if t.lo <= 0 <= t.hi else min(abs(t.lo), abs(t.hi))
                return replace(e, args=args, type=IntType(lo, hi))
            if len(args) < 2:
                self.error("E108", f"{e.func.value} takes at least 2 arguments", e.span)
            if e.func is Func.MIN:
                t = IntType(min(x.lo for x in ts), min(x.hi for x in ts))
            else:
                t = IntType(max(x.lo for x in ts), max(x.hi for x in ts))
            return replace(e, args=args, type=t)
        if isinstance(e, Temporal):
            return self.temporal(e, sc)
        return e

    def expect_int(self, e: Expr) -> None:
        if e.type is not None and not isinstance(e.type, IntType):
            self.error("E140", f"expected an integer, found {e.type}", e.span)

    def binary(self, e: Binary, sc: Scope_) -> Expr:
        a, b = self._expr(e.left, sc), self._expr(e.right, sc)
        op = e.op
        if op in (BinOp.AND, BinOp.OR, BinOp.IMPLIES, BinOp.IFF):
            self.expect_bool(a, a.type)
            self.expect_bool(b, b.type)
            return replace(e, left=a, right=b, type=BOOL)
        if op in (BinOp.EQ, BinOp.NE):
            if a.type is not None and b.type is not None and not same_kind(a.type, b.type):
                self.error("E140", f"cannot compare {a.type} with {b.type}", e.span, _type_hint(a.type))
            return replace(e, left=a, right=b, type=BOOL)
        self.expect_int(a)
        self.expect_int(b)
        if op in (BinOp.LT, BinOp.LE, BinOp.GT, BinOp.GE):
            return replace(e, left=a, right=b, type=BOOL)
        ta = a.type if isinstance(a.type, IntType) else IntType(0, 0)
        tb = b.type if isinstance(b.type, IntType) else IntType(0, 0)
        if op in (BinOp.DIV, BinOp.MOD) and self.is_constant(b):
            try:
                if evaluate(b, ConstFrame()) == 0:
                    self.error("E151", f"{op.value} by zero", b.span, "")
            except (LookupError, SemanticRuntimeError, TypeError, ValueError):
                pass
        return replace(e, left=a, right=b, type=_interval(op, ta, tb))

    def temporal(self, e: Temporal, sc: Scope_) -> Expr:
        args = tuple(self._expr(a, sc) for a in e.args)
        for a in args:
            self.expect_bool(a, a.type)
        if sc.ctx is Ctx.LTL and e.op.is_ctl:
            self.error("E130", f"'{e.op.value}' is a CTL operator in an ltl spec", e.span,
                       "use G F X U R W in 'ltl', or write the property as 'ctl'")
        elif sc.ctx is Ctx.CTL and not e.op.is_ctl:
            self.error("E130", f"'{e.op.value}' is an LTL operator in a ctl spec", e.span,
                       "CTL operators are AG AF AX EG EF EX A[p U q] E[p U q]")
        elif sc.ctx not in (Ctx.LTL, Ctx.CTL):
            self.error("E130", f"temporal operator '{e.op.value}' outside an ltl or ctl spec",
                       e.span, "write it as 'ltl NAME: ...' (or an invariant without it)")
        return replace(e, args=args, type=BOOL)

    def name(self, e: Name, sc: Scope_) -> Expr:
        parts = e.parts
        if len(parts) == 2 and parts[0] in self.enums:
            et = self.enums[parts[0]]
            if parts[1] not in et.members:
                self.error("E104", f"enum '{et.name}' has no member '{parts[1]}'", e.span,
                           _did_you_mean(parts[1], et.members) or f"members: {', '.join(et.members)}")
            return EnumLit(et.name, parts[1], type=et, span=e.span, qualified=True)
        if len(parts) > 1:
            if sc.ctx in (Ctx.INVARIANT, Ctx.LTL, Ctx.CTL, Ctx.FAIR):
                hint = "a node is read with an attribute: 'node.active', 'node.success', 'node.status == running'"
            else:
                hint = "variables have plain names; enum members may be written 'Enum.member'"
            self.error("E102", f"unknown name '{'.'.join(parts)}'", e.span, hint)
            return replace(e, type=None)
        n = parts[0]
        if n in sc.locals:
            return VarRef(n, Scope.LOCAL, type=sc.locals[n].type, span=e.span)
        if n in sc.params:
            return ParamRef(n, type=sc.params[n].type, span=e.span)
        if n in self.vars:
            v = self.vars[n]
            if sc.ctx is Ctx.CONST:
                self.error("E150", f"'{n}' is a variable; this must be a constant expression", e.span,
                           "use literals and 'const' names only")
            elif sc.ctx is Ctx.ASSUME and v.scope is not Scope.ENVIRONMENT:
                self.error("E121", f"assume reads blackboard variable '{n}'", e.span,
                           "assumptions constrain the environment only; read environment variables")
            elif sc.readable is not None and n not in sc.readable:
                self.error("E124", f"action '{sc.action}' reads '{n}' but does not declare it", e.span,
                           f"add it to the action's 'reads' list: 'reads {n}'")
            sc.reads.add(n)
            return VarRef(n, v.scope, type=v.type, span=e.span)
        if n in self.consts:
            c = self.consts[n]
            return ConstRef(n, c.value, type=c.type, span=e.span)
        if n in self.member_of:
            owners = self.member_of[n]
            if len(owners) > 1:
                self.error("E105", f"'{n}' is a member of several enums: {', '.join(owners)}", e.span,
                           f"qualify it: '{owners[0]}.{n}'")
            et = self.enums[owners[0]]
            return EnumLit(et.name, n, type=et, span=e.span)
        if sc.ctx is Ctx.CONST and n in self.declared_variables:
            # constants (and type bounds) are resolved before the variables they would read
            self.error("E150", f"'{n}' is a variable; this must be a constant expression", e.span,
                       "use literals and 'const' names only")
            return replace(e, type=None)
        visible = {*self.vars, *self.consts, *self.member_of, *sc.locals, *sc.params}
        self.error("E102", f"unknown name '{n}'", e.span,
                   _did_you_mean(n, visible) or "declare it in 'blackboard', 'environment' or as a 'const'")
        return replace(e, type=None)


def _type_hint(t: Type | None) -> str:
    if isinstance(t, EnumType):
        return f"{t.name} values are {', '.join(t.members)}"
    if isinstance(t, BoolType):
        return "bool values are true and false"
    if isinstance(t, StatusType):
        return "a status is success, failure, running or invalid"
    return ""


@dataclass(frozen=True)
class ConstOverride:
    """A constant's value given at compile time: the parsed (unresolved) expression and the
    option as the user wrote it (`-D LOSS_TICKS=20`), for messages."""

    expr: Expr
    option: str


def _kind_of(t: Type | None) -> str:
    if isinstance(t, EnumType):
        return f"a member of enum {t.name}"
    if isinstance(t, BoolType):
        return "a bool"
    if isinstance(t, IntType):
        return "an int"
    return "a value"


def resolve(mission: Mission) -> tuple[Mission, list[Diagnostic], set[str]]:
    """Resolve names and types. Returns the model, diagnostics, and the variables read."""
    r = Resolver(mission)
    out = r.run()
    return out, r.diags, r.reads_by_anyone
