"""The C++17 backend: a self-contained project (runtime header, mission, replay driver, CMake).

`emit(mission, options)` returns the files of a folder that builds with g++ or cmake alone:

- `bt_runtime.hpp`: the runtime shipped in `bt_dsl.codegen/runtime` (statuses, composites,
  decorators, leaves with halting, errors, allowed-outcome sets, a tiny JSON reader/writer,
  and the mission-independent replay driver `bt::replay::run<Mission, Factory>`);
- `mission.hpp` / `mission.cpp`: the mission's constants, enums, the typed `Blackboard` and
  `Environment`, one class per check and action (the model's deterministic logic generated;
  each open choice a virtual hook `choose_<label>` answering the first allowed outcome by
  default, its answer checked at run time), a `LeafFactory` to substitute leaf subclasses,
  and `Mission` (tree construction, `tick(env)`, trace input and output);
- `main.cpp`: the replay driver (input trace on stdin, output trace on stdout, the same lines
  as `bt-compile run --format json`): the leaf subclasses answering hooks from the trace and
  their factory, handed to the runtime's driver;
- `CMakeLists.txt`.

The view model (every identifier, every line of generated logic) is built here; the templates
in `codegen/templates/cpp/` only interpolate. Identifiers go through one `Namer` per C++ scope,
mangled against C++ keywords, the macros of the standard headers the project includes and
the names of the runtime, so hostile names (`std`, `main`, `NULL`, `errno`) still compile.
"""

from __future__ import annotations

import json
import re
import textwrap
from dataclasses import dataclass, field
from importlib import resources

from bt_dsl.codegen import CPP_RESERVED, Namer, ascii_identifier, header_lines, render

from bt_dsl import __version__
from bt_dsl.errors import BtError, Diagnostic
from bt_dsl.model import (
    ActionDef,
    AnyValue,
    Assign,
    Binary,
    BinOp,
    BoolLit,
    BoolType,
    Call,
    CheckDef,
    Composite,
    CompositeKind,
    ConstRef,
    Decorator,
    DecoratorKind,
    EnumLit,
    EnumType,
    Exactly,
    Expr,
    Func,
    If,
    InRange,
    InSet,
    IntLit,
    IntType,
    Ite,
    Leaf,
    LeafKind,
    Mission,
    Node,
    OneOf,
    OneShotPolicy,
    Parallel,
    ParallelPolicy,
    ParamRef,
    Return,
    Scope,
    Status,
    Type,
    Unary,
    UnOp,
    VarDecl,
    VarRef,
)
from bt_dsl.model.docs import doc_text
from bt_dsl.model.evaluate import ConstFrame, evaluate
from bt_dsl.model.expr import walk
from bt_dsl.model.stmt import choices_of, walk_stmts

TARGET = "cpp"

#: What the backend can express: every construct of the language, provided that every
#: integer the mission can compute fits in int64 (otherwise: diagnostic E190).
CAPABILITIES = frozenset({
    "sequence", "selector", "memory", "parallel.success_on_all", "parallel.success_on_one",
    "parallel.success_on_selected", "parallel.synchronise", *(k.value for k in DecoratorKind),
    "check", "action", "params", "locals", "on_halt", "nondeterministic.value",
    "nondeterministic.status", "nondeterministic.initial", "environment",
})

INT64_MIN, INT64_MAX = -(2 ** 63), 2 ** 63 - 1

#: Macros that glibc and libstdc++ define in the headers a generated project includes (found
#: with `g++ -dM -E`; tests/backends/test_cpp.py checks the list against the installed
#: compiler). A mission name equal to one would be replaced by the preprocessor.
STD_MACROS = frozenset("""
BIG_ENDIAN BUFSIZ BYTE_ORDER CLOCKS_PER_SEC EOF EXIT_FAILURE EXIT_SUCCESS FILENAME_MAX FOPEN_MAX
LITTLE_ENDIAN L_ctermid L_cuserid L_tmpnam MB_CUR_MAX NULL PDP_ENDIAN P_tmpdir RAND_MAX SEEK_CUR
SEEK_DATA SEEK_END SEEK_HOLE SEEK_SET TMP_MAX TIME_UTC WEOF WCHAR_MAX WCHAR_MIN WINT_MAX WINT_MIN
SIZE_MAX SIZE_WIDTH PTRDIFF_MAX PTRDIFF_MIN PTRDIFF_WIDTH SIG_ATOMIC_MAX SIG_ATOMIC_MIN
SIG_ATOMIC_WIDTH WCHAR_WIDTH WINT_WIDTH INTMAX_C INTMAX_MAX INTMAX_MIN INTMAX_WIDTH UINTMAX_C
UINTMAX_MAX UINTMAX_WIDTH INTPTR_MAX INTPTR_MIN INTPTR_WIDTH UINTPTR_MAX UINTPTR_WIDTH
alloca errno offsetof stderr stdin stdout strdupa strndupa sched_priority be16toh be32toh be64toh
htobe16 htobe32 htobe64 htole16 htole32 htole64 le16toh le32toh le64toh pthread_cleanup_pop
pthread_cleanup_pop_restore_np pthread_cleanup_push pthread_cleanup_push_defer_np
assert unix linux i386 CSIGNAL NFDBITS
""".split()) | frozenset(
    f"{p}INT{w}_{s}" for p in ("", "U") for w in (8, 16, 32, 64) for s in ("C", "MAX", "MIN", "WIDTH")
) | frozenset(
    f"{p}INT_{k}{w}_{s}" for p in ("", "U") for k in ("FAST", "LEAST") for w in (8, 16, 32, 64)
    for s in ("MAX", "MIN", "WIDTH")
)

#: Names the runtime and the generated code use unqualified: a mission identifier must not
#: take one (the runtime's classes and methods, generated types and helpers).
RUNTIME_NAMES = frozenset("""
bt std Status to_string Error Fault ContractViolation InputError show Allowed show_allowed
Context Node Leaf Composite Sequence Selector ParallelPolicy Parallel Decorator Remap Repeat
Retry Timeout OneShot Tree json abs count min max tick stop status path current_tick observed
halted observe note_stop update on_halt range_fault checked div mod range_choice allowed
add_child children child select initialise terminate finish tick_root tick_number size node
root add adopt kind variable label leaf what is_range first contains items lo hi deduped range
Environment Blackboard LeafArgs LeafFactory Mission name parse from_json put options args
factory at environment blackboard write_observation apply_init environment_from_json build
m_bb m_env ctx bb env sensed out init kKeys kNames kJsonPaths kNodeCount tick_text
Choices ReplayFactory read_input emit get set replay run
""".split())

RESERVED = CPP_RESERVED | STD_MACROS | RUNTIME_NAMES

#: Local variables of the generated trace functions; an enum type of the same name would be
#: hidden by them where those functions declare a value of the type.
FUNCTION_LOCALS = frozenset({"x", "j", "kv", "e", "i", "known", "first"})


def _is_macro_like(s: str) -> bool:
    """Upper-case names of the standard headers' macro families (`EINVAL`, `CLOCK_TAI`)."""
    if not re.fullmatch(r"[A-Z][A-Z0-9_]*", s):
        return False
    if s.startswith(("ADJ_", "ATOMIC_", "CLOCK_", "CLONE_", "CPU_", "FD_", "LC_", "MOD_",
                     "PTHREAD_", "RENAME_", "SCHED_", "STA_", "TIMER_")):
        return True
    # errno values (EINVAL, E2BIG) and wait-status macros (WNOHANG, WEXITSTATUS)
    return bool(re.fullmatch(r"E[A-Z0-9]+|W[A-Z]+", s)) and s in _ERRNO_AND_WAIT


_ERRNO_AND_WAIT = frozenset("""
E2BIG EACCES EADDRINUSE EADDRNOTAVAIL EADV EAFNOSUPPORT EAGAIN EALREADY EBADE EBADF EBADFD
EBADMSG EBADR EBADRQC EBADSLT EBFONT EBUSY ECANCELED ECHILD ECHRNG ECOMM ECONNABORTED
ECONNREFUSED ECONNRESET EDEADLK EDEADLOCK EDESTADDRREQ EDOM EDOTDOT EDQUOT EEXIST EFAULT EFBIG
EHOSTDOWN EHOSTUNREACH EHWPOISON EIDRM EILSEQ EINPROGRESS EINTR EINVAL EIO EISCONN EISDIR EISNAM
EKEYEXPIRED EKEYREJECTED EKEYREVOKED EL2HLT EL2NSYNC EL3HLT EL3RST ELIBACC ELIBBAD ELIBEXEC
ELIBMAX ELIBSCN ELNRNG ELOOP EMEDIUMTYPE EMFILE EMLINK EMSGSIZE EMULTIHOP ENAMETOOLONG ENAVAIL
ENETDOWN ENETRESET ENETUNREACH ENFILE ENOANO ENOBUFS ENOCSI ENODATA ENODEV ENOENT ENOEXEC ENOKEY
ENOLCK ENOLINK ENOMEDIUM ENOMEM ENOMSG ENONET ENOPKG ENOPROTOOPT ENOSPC ENOSR ENOSTR ENOSYS
ENOTBLK ENOTCONN ENOTDIR ENOTEMPTY ENOTNAM ENOTRECOVERABLE ENOTSOCK ENOTSUP ENOTTY ENOTUNIQ ENXIO
EOPNOTSUPP EOVERFLOW EOWNERDEAD EPERM EPFNOSUPPORT EPIPE EPROTO EPROTONOSUPPORT EPROTOTYPE ERANGE
EREMCHG EREMOTE EREMOTEIO ERESTART ERFKILL EROFS ESHUTDOWN ESOCKTNOSUPPORT ESPIPE ESRCH ESRMNT
ESTALE ESTRPIPE ETIME ETIMEDOUT ETOOMANYREFS ETXTBSY EUCLEAN EUNATCH EUSERS EWOULDBLOCK EXDEV
EXFULL WCONTINUED WEXITED WEXITSTATUS WIFCONTINUED WIFEXITED WIFSIGNALED WIFSTOPPED WNOHANG
WNOWAIT WSTOPPED WSTOPSIG WTERMSIG WUNTRACED
""".split())


def cpp_base(name: str) -> str:
    """`name` as the stem of a C++ identifier: ASCII, no `__`, not starting with `_`."""
    s = re.sub(r"_{2,}", "_", ascii_identifier(name))
    if s.startswith("_"):
        s = "u" + s
    if _is_macro_like(s):
        s = s + "_"
    return s


class Names:
    """Identifiers of one C++ scope; `child()` opens a nested scope that avoids this one's."""

    def __init__(self, used: set[str] | None = None, reserved: frozenset[str] = RESERVED):
        self.namer = Namer(reserved)
        if used:
            self.namer.used |= used

    def __call__(self, key: object, name: str) -> str:
        return self.namer(key, cpp_base(name))

    def child(self) -> Names:
        return Names(set(self.namer.used))


# ---- literals -------------------------------------------------------------------------------


def cpp_string(s: str) -> str:
    """A C++ string literal holding the UTF-8 bytes of `s` (octal escapes beyond ASCII)."""
    out = ['"']
    for b in s.encode("utf-8"):
        c = chr(b)
        if c in '"\\':
            out.append("\\" + c)
        elif 0x20 <= b < 0x7F and c != "?":  # `?` escaped: no trigraph can form
            out.append(c)
        else:
            out.append(f"\\{b:03o}")
    out.append('"')
    return "".join(out)


def json_text(s: str) -> str:
    """`s` as Python's json.dumps writes it (the interpreter's trace writer)."""
    return json.dumps(s)


def int_literal(v: int) -> str:
    if v == INT64_MIN:
        return "(-9223372036854775807 - 1)"
    return str(v)


def comment_lines(text: str, prefix: str = "// ") -> list[str]:
    return [(prefix + ln).rstrip() for ln in text.splitlines()] if text else []


# ---- expressions ----------------------------------------------------------------------------

ATOM, UNARY, MUL, ADD, REL, EQ, AND, OR, TERN = 0, 3, 5, 6, 9, 10, 14, 15, 16

_ARITH = {BinOp.ADD: ("+", ADD), BinOp.SUB: ("-", ADD), BinOp.MUL: ("*", MUL)}
_REL = {BinOp.LT: "<", BinOp.LE: "<=", BinOp.GT: ">", BinOp.GE: ">="}


class Context:
    """How one scope (a leaf class) spells variables, constants, parameters and enum members."""

    def __init__(self, unit: Unit, getters: dict[str, str] | None = None,
                 members: dict[str, str] | None = None, assigning: str = ""):
        self.unit = unit
        self.getters = getters or {}
        self.members = members or {}
        self.assigning = assigning

    def at(self, assigning: str) -> Context:
        return Context(self.unit, self.getters, self.members, assigning)


def _narrow(e: Expr) -> bool:
    """Whether C++ types `e` as `int` (literals): arithmetic on two of them is widened."""
    if isinstance(e, IntLit):
        return True
    if isinstance(e, Unary) and e.op is UnOp.NEG:
        return _narrow(e.arg)
    if isinstance(e, Ite):
        return _narrow(e.then) and _narrow(e.other)
    return False


def expr(e: Expr, cx: Context) -> str:
    return _expr(e, cx)[0]


def _wrap(text_level: tuple[str, int], limit: int) -> str:
    text, level = text_level
    return f"({text})" if level > limit else text


def _expr(e: Expr, cx: Context) -> tuple[str, int]:
    u = cx.unit
    if isinstance(e, BoolLit):
        return ("true" if e.value else "false", ATOM)
    if isinstance(e, IntLit):
        return (int_literal(e.value), ATOM if e.value >= 0 else UNARY)
    if isinstance(e, EnumLit):
        return (u.enum_member(e.enum, e.member), ATOM)
    if isinstance(e, ConstRef):
        return (u.consts[e.name], ATOM)
    if isinstance(e, VarRef):
        if e.scope is Scope.LOCAL:
            return (cx.members[("local", e.name)], ATOM)
        return (cx.getters[e.name] + "()", ATOM)
    if isinstance(e, ParamRef):
        return (cx.members[("param", e.name)], ATOM)
    if isinstance(e, Unary):
        inner = _expr(e.arg, cx)
        if e.op is UnOp.NOT:
            return ("!" + _wrap(inner, UNARY), UNARY)
        text = _wrap(inner, UNARY)
        if text.startswith("-"):
            text = f"({text})"
        return ("-" + text, UNARY)
    if isinstance(e, Binary):
        return _binary(e, cx)
    if isinstance(e, Ite):
        c = _wrap(_expr(e.cond, cx), OR)
        t = _wrap(_expr(e.then, cx), OR)
        o = _wrap(_expr(e.other, cx), OR)
        return (f"{c} ? {t} : {o}", TERN)
    if isinstance(e, InSet):
        x = _wrap(_expr(e.elem, cx), ADD)
        parts = [f"{x} == {_wrap(_expr(i, cx), ADD)}" for i in e.items]
        return (" || ".join(parts), EQ if len(parts) == 1 else OR)
    if isinstance(e, Call):
        args = ", ".join(expr(a, cx) for a in e.args)
        if e.func is Func.MIN:
            return (f"std::min<std::int64_t>({{{args}}})", ATOM)
        if e.func is Func.MAX:
            return (f"std::max<std::int64_t>({{{args}}})", ATOM)
        if e.func is Func.ABS:
            return (f"bt::abs({args})", ATOM)
        return (f"bt::count({{{args}}})", ATOM)
    raise TypeError(f"the C++ backend cannot evaluate {type(e).__name__} in a leaf")


def _binary(e: Binary, cx: Context) -> tuple[str, int]:
    op = e.op
    if op in _ARITH:
        sym, level = _ARITH[op]
        left, right = _expr(e.left, cx), _expr(e.right, cx)
        lt = _wrap(left, level)
        if _narrow(e.left) and _narrow(e.right):
            lt = f"std::int64_t{{{left[0]}}}" if isinstance(e.left, IntLit) and e.left.value >= 0 \
                else f"static_cast<std::int64_t>({left[0]})"
        return (f"{lt} {sym} {_wrap(right, level - 1)}", level)
    if op in (BinOp.DIV, BinOp.MOD):
        fn = "div" if op is BinOp.DIV else "mod"
        return (f"{fn}({expr(e.left, cx)}, {expr(e.right, cx)}, {cpp_string(cx.assigning)})", ATOM)
    if op in _REL:
        return (f"{_wrap(_expr(e.left, cx), ADD)} {_REL[op]} {_wrap(_expr(e.right, cx), ADD)}", REL)
    if op in (BinOp.EQ, BinOp.NE, BinOp.IFF):
        sym = "!=" if op is BinOp.NE else "=="
        return (f"{_wrap(_expr(e.left, cx), ADD)} {sym} {_wrap(_expr(e.right, cx), ADD)}", EQ)
    if op is BinOp.AND:
        return (f"{_wrap(_expr(e.left, cx), AND)} && {_wrap(_expr(e.right, cx), AND)}", AND)
    if op is BinOp.OR:
        return (f"{_or_operand(e.left, cx)} || {_or_operand(e.right, cx)}", OR)
    if op is BinOp.IMPLIES:
        return (f"!{_wrap(_expr(e.left, cx), UNARY)} || {_or_operand(e.right, cx)}", OR)
    raise TypeError(op)


def _or_operand(e: Expr, cx: Context) -> str:
    text, level = _expr(e, cx)
    # `a && b` inside `||` is parenthesised: g++ -Wparentheses asks for it
    return f"({text})" if level == AND or level > OR else text


# ---- types and values -----------------------------------------------------------------------


def const_value(e: Expr):
    return evaluate(e, ConstFrame())


def type_values(t: Type) -> tuple | range:
    if isinstance(t, IntType):
        return range(t.lo, t.hi + 1)
    return t.values()


def init_domain(v: VarDecl) -> tuple | range:
    """The values `v` may take initially, in written order (as the interpreter reads them)."""
    c = v.init
    if c is None or isinstance(c, AnyValue):
        return type_values(v.type)  # type: ignore[arg-type]
    if isinstance(c, Exactly):
        return (const_value(c.expr),)
    if isinstance(c, OneOf):
        out: list = []
        for i in c.items:
            x = const_value(i)
            if not any(type(x) is type(o) and x == o for o in out):
                out.append(x)
        return tuple(out)
    return range(const_value(c.lo), const_value(c.hi) + 1)


def is_choice(v: VarDecl) -> bool:
    return v.init is None or not isinstance(v.init, Exactly)


def show_value(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, Status):
        return x.value
    return str(x)


def show_options(dom) -> str:
    """The interpreter's `show_options`: at most 8 values, then the count."""
    opts = list(dom[:9]) if isinstance(dom, range) else list(dom)
    n = len(dom)
    text = ", ".join(show_value(o) for o in opts[:8])
    return text + (f", ... ({n} values)" if n > 8 else "")


@dataclass
class EnumView:
    name: str
    doc: list[str]
    members: list[tuple[str, str]]  # (C++ member, as written)


@dataclass
class ConstView:
    name: str
    type: str
    value: str
    doc: list[str]


@dataclass
class FieldView:
    type: str
    name: str
    init: str
    comment: str


@dataclass
class LeafView:
    """One check or action class: its declaration lines and its method definitions."""

    cls: str
    factory: str
    params: list[tuple[str, str]]  # (C++ type, member name)
    decl: list[str]
    defs: list[str]
    hooks: list[HookView] = field(default_factory=list)
    locals: list[tuple[str, str, Type]] = field(default_factory=list)  # (local, member, type)


@dataclass
class HookView:
    method: str
    type: str
    label: str


class Unit:
    """Names and types shared by every file of one mission."""

    def __init__(self, m: Mission, namespace: str | None = None):
        self.m = m
        self.names = Names()
        self.namespace = cpp_base(namespace or m.name or "mission")
        if self.namespace in RESERVED or re.fullmatch(r"Replay\d+", self.namespace):
            self.namespace += "_"
        n = self.names
        self.enums: dict[str, str] = {
            e.name: n(("enum", e.name), e.name + ("_" if cpp_base(e.name) in FUNCTION_LOCALS else ""))
            for e in m.enums}
        self.members: dict[tuple[str, str], str] = {}
        for e in m.enums:
            en = Names()
            for mem in e.members:
                self.members[(e.name, mem)] = en(mem, mem)
        self.consts = {c.name: n(("const", c.name), c.name) for c in m.consts}
        self.vars = {v.name: n(("var", v.name), v.name) for v in (*m.blackboard, *m.environment.vars)}
        # the fields of `Blackboard` and `Environment` live in their own scope: only keywords,
        # macros and the type names the structs mention are off limits there
        fields = Names(reserved=CPP_RESERVED | STD_MACROS | {"bt", "std", "Blackboard", "Environment",
                                                             *self.enums.values()})
        self.fields = {v.name: fields(v.name, v.name) for v in (*m.blackboard, *m.environment.vars)}
        self.setters = {v.name: n(("set", v.name), "set_" + v.name) for v in m.blackboard}
        self.classes = {d.name: n(("class", d.name), d.name) for d in (*m.checks, *m.actions)}
        self.factories = {d.name: n(("make", d.name), "make_" + d.name) for d in (*m.checks, *m.actions)}

    def ctype(self, t: Type) -> str:
        if isinstance(t, BoolType):
            return "bool"
        if isinstance(t, IntType):
            return "std::int64_t"
        if isinstance(t, EnumType):
            return self.enums[t.name]
        raise TypeError(t)

    def enum_member(self, enum: str, member: str) -> str:
        return f"{self.enums[enum]}::{self.members[(enum, member)]}"

    def value(self, x, t: Type) -> str:
        if isinstance(t, EnumType):
            return self.enum_member(t.name, x)
        if isinstance(x, bool):
            return "true" if x else "false"
        return int_literal(x)

    def first_value(self, v: VarDecl) -> str:
        dom = init_domain(v)
        return self.value(dom[0], v.type)  # type: ignore[arg-type]


# ---- statements -----------------------------------------------------------------------------

IND = "  "
STATUS = {Status.SUCCESS: "bt::Status::Success", Status.FAILURE: "bt::Status::Failure",
          Status.RUNNING: "bt::Status::Running"}


class LeafWriter:
    """Writes the class of one check or action definition."""

    def __init__(self, unit: Unit, d: CheckDef | ActionDef):
        self.u = unit
        self.d = d
        self.names = unit.names.child()
        self.cls = unit.classes[d.name]
        self.members: dict[tuple[str, str], str] = {}
        for p in d.params:
            self.members[("param", p.name)] = self.names(("param", p.name), p.name)
        self.local_decls: tuple[VarDecl, ...] = d.locals if isinstance(d, ActionDef) else ()
        for v in self.local_decls:
            self.members[("local", v.name)] = self.names(("local", v.name), v.name)
        self.hooks: dict[str, HookView] = {}
        self.target_types: dict[str, Type] = {}
        if isinstance(d, ActionDef):
            for v in d.locals:
                self.target_types[v.name] = v.type  # type: ignore[assignment]
            for s in choices_of(d.body):
                if isinstance(s, Return):
                    self._hook(s.label, "bt::Status")
                else:
                    t = self._target_type(s)
                    self._hook(s.value.label, unit.ctype(t))
        self.cx = Context(unit, {n: unit.vars[n] for n in self.accessed()}, self.members)

    def _hook(self, label: str, ctype: str) -> None:
        self.hooks[label] = HookView(self.names(("hook", label), "choose_" + label.replace(".", "_")), ctype, label)

    def _target_type(self, s: Assign) -> Type:
        if s.scope is Scope.LOCAL:
            return self.target_types[s.target]
        return self.u.m.variables[s.target].type  # type: ignore[return-value]

    def accessed(self) -> list[str]:
        """Blackboard and environment variables this leaf reads or writes, in declaration order."""
        d = self.d
        names: set[str] = set()
        if isinstance(d, ActionDef):
            names |= set(d.reads) | set(d.writes)
            exprs = list(_stmt_exprs(d.body)) + list(_stmt_exprs(d.on_halt))
        else:
            exprs = [d.expr]
        for e in exprs:
            for x in walk(e):
                if isinstance(x, VarRef) and x.scope is not Scope.LOCAL:
                    names.add(x.name)
        order = [v.name for v in (*self.u.m.blackboard, *self.u.m.environment.vars)]
        return [n for n in order if n in names]

    # ---- the class ----
    def view(self) -> LeafView:
        d, u = self.d, self.u
        kind = "check" if isinstance(d, CheckDef) else "action"
        params = [(u.ctype(p.type), self.members[("param", p.name)]) for p in d.params]  # type: ignore[arg-type]
        ctor_params = ", ".join(["const LeafArgs& args", *(f"{t} {n}" for t, n in params)])
        decl = [*comment_lines(_signature(d, kind), "/// "), *comment_lines(doc_text(d.doc), "/// ")]
        decl.append(f"class {self.cls} : public bt::Leaf {{")
        decl.append(" public:")
        explicit = "explicit " if not params else ""
        decl.append(f"  {explicit}{self.cls}({ctor_params});")
        if self.hooks:
            decl.append("")
            decl.append("  // ---- hooks: the open choices of the model (default: the first allowed) ----")
            for h in self.hooks.values():
                decl.append(f"  /// {_hook_doc(d, h.label)}")
                decl.append(f"  virtual {h.type} {h.method}(const bt::Allowed<{h.type}>& options);")
        if self.local_decls:
            decl.append("")
            decl.append("  // ---- locals: kept by this leaf instance across ticks ----")
            for v in self.local_decls:
                decl.append(f"  {u.ctype(v.type)} {self.members[('local', v.name)]} = "  # type: ignore[arg-type]
                            f"{u.first_value(v)};  // {v.type}")
        decl.append("")
        decl.append(" protected:")
        decl.append("  bt::Status update() override;")
        if isinstance(d, ActionDef) and d.on_halt:
            decl.append("  void on_halt() override;")
        access = self.accessed()
        if access:
            decl.append("")
            decl.append(f"  // ---- declared access: {_access_text(d, access)} ----")
            for name in access:
                v = u.m.variables[name]
                where = "m_bb" if v.scope is Scope.BLACKBOARD else "m_env"
                one = f"  {u.ctype(v.type)} {u.vars[name]}() const {{ return {where}.{u.fields[name]}; }}"  # type: ignore[arg-type]
                if len(one) <= LINE_LIMIT:
                    decl.append(one)
                else:
                    decl += [f"  {u.ctype(v.type)} {u.vars[name]}() const {{", f"    return {where}.{u.fields[name]};", "  }"]  # type: ignore[arg-type]
            if isinstance(d, ActionDef):
                for name in d.writes:
                    v = u.m.variables[name]
                    if v.scope is not Scope.BLACKBOARD:
                        continue
                    t = u.ctype(v.type)  # type: ignore[arg-type]
                    if isinstance(v.type, IntType):
                        rhs = f"checked(v, {int_literal(v.type.lo)}, {int_literal(v.type.hi)}, {cpp_string(name)})"
                    else:
                        rhs = "v"
                    one = f"  void {u.setters[name]}({t} v) {{ m_bb.{u.fields[name]} = {rhs}; }}"
                    if len(one) <= LINE_LIMIT:
                        decl.append(one)
                    else:
                        decl += [f"  void {u.setters[name]}({t} v) {{", f"    m_bb.{u.fields[name]} = {rhs};", "  }"]
        if params:
            decl.append("")
            decl.append("  // ---- parameters of this instance ----")
            for t, n in params:
                decl.append(f"  const {t} {n};")
        decl.append("")
        decl.append(" private:")
        decl.append("  Blackboard& m_bb;")
        decl.append("  const Environment& m_env;")
        decl.append("};")

        defs: list[str] = []
        inits = ["bt::Leaf(args.ctx, args.path)", *(f"{n}({n})" for _, n in params),
                 "m_bb(args.bb)", "m_env(args.env)"]
        defs.append(f"{self.cls}::{self.cls}({ctor_params})")
        defs.append(f"    : {', '.join(inits)} {{}}")
        for h in self.hooks.values():
            defs.append("")
            defs.append(f"{h.type} {self.cls}::{h.method}(const bt::Allowed<{h.type}>& options) {{")
            defs.append("  return options.first();")
            defs.append("}")
        defs.append("")
        defs.append(f"bt::Status {self.cls}::update() {{")
        if isinstance(d, CheckDef):
            defs.append(f"  if ({expr(d.expr, self.cx)}) {{")
            defs.append("    return bt::Status::Success;")
            defs.append("  }")
            defs.append("  return bt::Status::Failure;")
        else:
            defs += self.stmts(d.body, 1)
        defs.append("}")
        if isinstance(d, ActionDef) and d.on_halt:
            defs.append("")
            defs.append(f"void {self.cls}::on_halt() {{")
            defs += self.stmts(d.on_halt, 1)
            defs.append("}")
        lv = LeafView(self.cls, u.factories[d.name], params, decl, defs, list(self.hooks.values()))
        lv.locals = [(v.name, self.members[("local", v.name)], v.type) for v in self.local_decls]  # type: ignore[misc]
        return lv

    # ---- statements ----
    def stmts(self, stmts, depth: int) -> list[str]:
        out: list[str] = []
        pad = IND * depth
        for s in stmts:
            for ln in comment_lines(doc_text(s.doc)):
                out.append(pad + ln)
            if isinstance(s, Assign):
                out += [pad + ln for ln in self.assign(s)]
            elif isinstance(s, If):
                for k, (cond, body) in enumerate(s.branches):
                    head = "if" if k == 0 else "} else if"
                    out.append(f"{pad}{head} ({expr(cond, self.cx)}) {{")
                    out += self.stmts(body, depth + 1)
                if s.orelse:
                    out.append(f"{pad}}} else {{")
                    out += self.stmts(s.orelse, depth + 1)
                out.append(f"{pad}}}")
            elif isinstance(s, Return):
                if not s.nondeterministic:
                    out.append(f"{pad}return {STATUS[s.statuses[0]]};")
                else:
                    h = self.hooks[s.label]
                    items = ", ".join(STATUS[x] for x in s.statuses)
                    out.append(f"{pad}{{")
                    out.append(f"{pad}{IND}static const bt::Allowed<bt::Status> options{{{items}}};")
                    out.append(f"{pad}{IND}return allowed({h.method}(options), options, {cpp_string(s.label)});")
                    out.append(f"{pad}}}")
        return out

    def _store(self, s: Assign, value: str) -> str:
        u = self.u
        if s.scope is Scope.LOCAL:
            member = self.members[("local", s.target)]
            t = self.target_types[s.target]
            if isinstance(t, IntType):
                value = f"checked({value}, {int_literal(t.lo)}, {int_literal(t.hi)}, {cpp_string(s.target)})"
            return f"{member} = {value};"
        return f"{u.setters[s.target]}({value});"

    def assign(self, s: Assign) -> list[str]:
        c = s.value
        cx = self.cx.at(s.target)
        t = self._target_type(s)
        if isinstance(c, Exactly):
            return [self._store(s, expr(c.expr, cx))]
        ct = self.u.ctype(t)
        h = self.hooks[c.label]
        if isinstance(c, OneOf):
            items = ", ".join(expr(i, cx) for i in c.items)
            static = all(_is_constant(i) for i in c.items)
            if static:
                opts = f"static const bt::Allowed<{ct}> options = bt::Allowed<{ct}>::deduped({{{items}}});"
            else:
                opts = f"const bt::Allowed<{ct}> options = bt::Allowed<{ct}>::deduped({{{items}}});"
        elif isinstance(c, InRange):
            opts = (f"const bt::Allowed<{ct}> options = range_choice({expr(c.lo, cx)}, "
                    f"{expr(c.hi, cx)}, {cpp_string(s.target)});")
        else:  # AnyValue: every value of the target's type
            if isinstance(t, IntType):
                opts = (f"static const bt::Allowed<{ct}> options = bt::Allowed<{ct}>::range("
                        f"{int_literal(t.lo)}, {int_literal(t.hi)});")
            else:
                items = ", ".join(self.u.value(x, t) for x in t.values())  # type: ignore[union-attr]
                opts = f"static const bt::Allowed<{ct}> options{{{items}}};"
        chosen = f"allowed({h.method}(options), options, {cpp_string(c.label)})"
        return ["{", IND + opts, IND + self._store(s, chosen), "}"]


def _is_constant(e: Expr) -> bool:
    return not any(isinstance(x, (VarRef, ParamRef)) for x in walk(e))


def _stmt_exprs(stmts):
    for s in walk_stmts(stmts):
        if isinstance(s, Assign):
            c = s.value
            if isinstance(c, Exactly):
                yield c.expr
            elif isinstance(c, OneOf):
                yield from c.items
            elif isinstance(c, InRange):
                yield c.lo
                yield c.hi
        elif isinstance(s, If):
            for cond, _ in s.branches:
                yield cond


def _signature(d, kind: str) -> str:
    params = ", ".join(f"{p.name}: {p.type}" for p in d.params)
    head = f"{kind} {d.name}" + (f"({params})" if d.params else "")
    return head + (f": {_access_text(d)}" if isinstance(d, ActionDef) and (d.reads or d.writes) else "")


def _access_text(d, reads: list[str] | None = None) -> str:
    if isinstance(d, CheckDef):
        return "reads " + ", ".join(reads or [])
    parts = []
    if d.reads:
        parts.append("reads " + ", ".join(d.reads))
    if d.writes:
        parts.append("writes " + ", ".join(d.writes))
    return "; ".join(parts) or "none"


def _hook_doc(d: ActionDef, label: str) -> str:
    for s in choices_of(d.body):
        if isinstance(s, Return) and s.label == label:
            return f"`{label}`: the status, one of " + " | ".join(x.value for x in s.statuses) + "."
        if isinstance(s, Assign) and s.value.label == label:
            c = s.value
            what = {OneOf: "one of a set", InRange: "an integer of a range", AnyValue: "any value of its type"}
            return f"`{label}`: the value assigned to `{s.target}`, {what[type(c)]}."
    return f"`{label}`"


# ---- the tree -------------------------------------------------------------------------------

_REMAPS = {
    DecoratorKind.SUCCESS_IS_FAILURE: ("Success", "Failure"),
    DecoratorKind.FAILURE_IS_SUCCESS: ("Failure", "Success"),
    DecoratorKind.FAILURE_IS_RUNNING: ("Failure", "Running"),
    DecoratorKind.RUNNING_IS_FAILURE: ("Running", "Failure"),
    DecoratorKind.RUNNING_IS_SUCCESS: ("Running", "Success"),
    DecoratorKind.SUCCESS_IS_RUNNING: ("Success", "Running"),
}


def tree_lines(unit: Unit) -> tuple[list[str], dict[str, str]]:
    """The statements of `Mission::build` (pre-order) and, per leaf with locals, its member."""
    m = unit.m
    index = {n.path: i for i, n in enumerate(m.nodes)}  # type: ignore[attr-defined]
    parents = _parents(m)
    out: list[str] = []
    leaf_members: dict[str, str] = {}
    if not m.leaves:
        out.append("(void)factory;  // a tree without leaves")
    for i, n in enumerate(m.nodes):
        var = f"n{i}"
        path = cpp_string(n.path)  # type: ignore[attr-defined]
        parent = parents.get(n.path)  # type: ignore[attr-defined]
        selecting = parent is not None and isinstance(parent, Parallel) \
            and parent.policy is ParallelPolicy.SUCCESS_ON_SELECTED and n.name in parent.selected  # type: ignore[attr-defined]
        if isinstance(n, Composite):
            cls = "bt::Sequence" if n.kind is CompositeKind.SEQUENCE else "bt::Selector"
            make = f"add<{cls}>({path}, {'true' if n.memory else 'false'})"
        elif isinstance(n, Parallel):
            pol = {ParallelPolicy.SUCCESS_ON_ALL: "SuccessOnAll", ParallelPolicy.SUCCESS_ON_ONE: "SuccessOnOne",
                   ParallelPolicy.SUCCESS_ON_SELECTED: "SuccessOnSelected"}[n.policy]
            sync = "true" if n.synchronise else "false"
            make = f"add<bt::Parallel>({path}, bt::ParallelPolicy::{pol}, {sync})"
        elif isinstance(n, Decorator):
            k = n.kind
            if k is DecoratorKind.INVERTER:
                make = f"add<bt::Remap>({path}, bt::Status::Success, bt::Status::Failure, true)"
            elif k in _REMAPS:
                a, b = _REMAPS[k]
                make = f"add<bt::Remap>({path}, bt::Status::{a}, bt::Status::{b})"
            elif k is DecoratorKind.ONE_SHOT:
                done = "true" if n.policy is OneShotPolicy.ON_COMPLETION else "false"
                make = f"add<bt::OneShot>({path}, {done})"
            else:
                cls = {DecoratorKind.REPEAT: "Repeat", DecoratorKind.RETRY: "Retry",
                       DecoratorKind.TIMEOUT: "Timeout"}[k]
                make = f"add<bt::{cls}>({path}, {n.count_value})"
        elif isinstance(n, Leaf):
            d = m.check_defs.get(n.definition) if n.kind is LeafKind.CHECK else m.action_defs[n.definition]
            vals = n.arg_values
            args = [f"at({path})"]
            for p in d.params:  # type: ignore[union-attr]
                args.append(unit.value(vals[p.name], p.type))  # type: ignore[arg-type]
            make = f"adopt(factory.{unit.factories[n.definition]}({', '.join(args)}))"
            if isinstance(d, ActionDef) and d.locals:
                leaf_members[n.path] = f"m_leaf{i}"
        else:  # pragma: no cover - the instance tree has no other node
            raise TypeError(type(n).__name__)
        used = bool(getattr(n, "children", ())) or parent is not None or n.path in leaf_members  # type: ignore[attr-defined]
        out.append(f"auto& {var} = {make};" if used else f"{make};")
        if n.path in leaf_members:  # type: ignore[attr-defined]
            out.append(f"{leaf_members[n.path]} = &{var};")  # type: ignore[attr-defined]
        if parent is not None:
            out.append(f"n{index[parent.path]}.add_child({var});")  # type: ignore[attr-defined]
        if selecting:
            out.append(f"n{index[parent.path]}.select({var});")  # type: ignore[union-attr]
    return out, leaf_members


_PARENTS: dict[int, tuple[Mission, dict]] = {}


def _parents(m: Mission) -> dict[str, Node]:
    hit = _PARENTS.get(id(m))
    if hit is not None and hit[0] is m:
        return hit[1]
    out = {}
    for p in m.nodes:
        for c in getattr(p, "children", ()):
            out[c.path] = p
    _PARENTS.clear()
    _PARENTS[id(m)] = (m, out)
    return out


# ---- traces: output lines, init and env objects ---------------------------------------------


def _put(unit: Unit, t: Type, value: str) -> str:
    if isinstance(t, EnumType):
        return f"bt::json::write_string(out, name({value}));"
    return f"bt::json::put(out, {value});"


def observation_lines(unit: Unit, leaf_views: dict[str, LeafView], leaf_members: dict[str, str]) -> list[str]:
    """The body of `Mission::write_observation`: keys in the interpreter's order."""
    m = unit.m
    out = ['out += "{\\"tick\\": ";', "out += std::to_string(tick_number());"]

    def text(raw: str) -> None:
        out.append(f"out += {cpp_string(raw)};")

    def section(title: str, items: list[tuple[str, Type, str]]) -> None:
        if not items:
            text(f", {json_text(title)}: {{}}")
            return
        for k, (key, t, value) in enumerate(items):
            text((f", {json_text(title)}: {{" if k == 0 else ", ") + f"{json_text(key)}: ")
            out.append(_put(unit, t, value))
        out.append("out += '}';")

    env = sorted(m.environment.vars, key=lambda v: v.name)
    section("env", [(v.name, v.type, f"m_env.{unit.fields[v.name]}") for v in env])  # type: ignore[misc]
    bb = sorted(m.blackboard, key=lambda v: v.name)
    section("blackboard", [(v.name, v.type, f"m_bb.{unit.fields[v.name]}") for v in bb])  # type: ignore[misc]
    leaves = sorted(leaf_members)
    if not leaves:
        text(', "locals": {}')
    else:
        for k, path in enumerate(leaves):
            leaf = m.node_by_path[path]
            lv = leaf_views[leaf.definition]  # type: ignore[attr-defined]
            text((', "locals": {' if k == 0 else ", ") + f"{json_text(path)}: {{")
            for j, (local, member, t) in enumerate(sorted(lv.locals, key=lambda x: x[0])):
                text(("" if j == 0 else ", ") + f"{json_text(local)}: ")
                out.append(_put(unit, t, f"{leaf_members[path]}->{member}"))
            out.append("out += '}';")
        out.append("out += '}';")
    text(', "status": {')
    out.append("for (std::size_t i = 0; i < size(); ++i) {")
    out.append('  if (i) out += ", ";')
    out.append("  out += kJsonPaths[i];")
    out.append('  out += ": \\"";')
    out.append("  out += bt::to_string(node(i).observed());")
    out.append("  out += '\"';")
    out.append("}")
    text('}, "halted": [')
    out.append("bool first = true;")
    out.append("for (std::size_t i = 0; i < size(); ++i) {")
    out.append("  if (!node(i).halted()) continue;")
    out.append('  if (!first) out += ", ";')
    out.append("  first = false;")
    out.append("  out += kJsonPaths[i];")
    out.append("}")
    text("]}")
    return out


def _domain_test(unit: Unit, v: VarDecl, var: str) -> str | None:
    """A C++ condition that `var` is an allowed initial value of `v` (None: every value)."""
    c = v.init
    t = v.type
    if c is None or isinstance(c, AnyValue):
        if isinstance(t, IntType):
            return f"{int_literal(t.lo)} <= {var} && {var} <= {int_literal(t.hi)}"
        return None
    if isinstance(c, InRange):
        return f"{int_literal(const_value(c.lo))} <= {var} && {var} <= {int_literal(const_value(c.hi))}"
    dom = init_domain(v)
    return " || ".join(f"{var} == {unit.value(x, t)}" for x in dom)  # type: ignore[arg-type]


def init_lines(unit: Unit, leaf_views: dict[str, LeafView], leaf_members: dict[str, str]) -> list[str]:
    """The body of `Mission::apply_init`: the interpreter's `InitValuations.resolve`."""
    m = unit.m
    entries: list[tuple[str, VarDecl, str]] = []
    for v in m.blackboard:
        entries.append((v.name, v, f"m_bb.{unit.fields[v.name]}"))
    for v in m.environment.vars:
        entries.append((v.name, v, f"m_env.{unit.fields[v.name]}"))
    for leaf in m.leaves:
        if leaf.path not in leaf_members:
            continue
        lv = leaf_views[leaf.definition]
        a = m.action_defs[leaf.definition]
        members = {name: member for name, member, _ in lv.locals}
        for v in a.locals:
            entries.append((f"{leaf.path}.{v.name}", v, f"{leaf_members[leaf.path]}->{members[v.name]}"))
    out = []
    if entries:
        out.append("static const char* const kKeys[] = {")
        for key, _, _ in entries:
            out.append(f"    {cpp_string(key)},")
        out.append("};")
    out.append("for (const auto& kv : init.members()) {")
    if entries:
        out.append("  const auto known = [&](const char* k) { return kv.first == k; };")
        out.append("  if (std::find_if(std::begin(kKeys), std::end(kKeys), known) == std::end(kKeys)) {")
    else:
        out.append("  {")
    out.append('    throw bt::InputError("tick 0: \'" + kv.first +')
    out.append('                         "\' is not a variable or a leaf local (`leaf/path.local`)");')
    out.append("  }")
    out.append("}")
    for key, v, target in entries:
        ct = unit.ctype(v.type)  # type: ignore[arg-type]
        dom = init_domain(v)
        opts = show_options(dom)
        key_lit = cpp_string(key)
        out.append(f"if (const bt::json::Value* j = init.find({key_lit})) {{")
        out.append(f"  {ct} x{{}};")
        test = _domain_test(unit, v, "x")
        cond = "!from_json(*j, x)" + (f" || !({test})" if test else "")
        out.append(f"  if ({cond}) {{")
        why = cpp_string(f" is not an allowed initial value of '{key}' (one of {opts})")
        out.append(f'    throw bt::InputError("tick 0: " + j->dump() + {why});')
        out.append("  }")
        out.append(f"  {target} = x;")
        if is_choice(v):
            out.append("} else {")
            why = cpp_string(f"tick 0: the input trace gives no initial value for '{key}' (one of {opts})")
            out.append(f"  throw bt::InputError({why});")
        out.append("}")
    return out


def env_lines(unit: Unit) -> list[str]:
    """The body of `Mission::environment_from_json` (the interpreter's `EnvValuations.parse`)."""
    m = unit.m
    out = ["Environment e = m_env;",
           "if (!env.is(bt::json::Value::Kind::Object)) {",
           '  throw bt::InputError(tick_text() + "the sensed environment must be an object");',
           "}"]
    names = [v.name for v in m.environment.vars]
    if names:
        out.append("static const char* const kNames[] = {")
        for n in names:
            out.append(f"    {cpp_string(n)},")
        out.append("};")
    out.append("for (const auto& kv : env.members()) {")
    if names:
        out.append("  const auto known = [&](const char* k) { return kv.first == k; };")
        out.append("  if (std::find_if(std::begin(kNames), std::end(kNames), known) == std::end(kNames)) {")
    else:
        out.append("  {")
    out.append('    throw bt::InputError(tick_text() + "\'" + kv.first + "\' is not an environment variable");')
    out.append("  }")
    out.append("}")
    for v in m.environment.vars:
        lit = cpp_string(v.name)
        t = v.type
        out.append(f"if (const bt::json::Value* j = env.find({lit})) {{")
        test = f"!from_json(*j, e.{unit.fields[v.name]})"
        if isinstance(t, IntType):
            f = f"e.{unit.fields[v.name]}"
            test += f" || {f} < {int_literal(t.lo)} || {f} > {int_literal(t.hi)}"
        out.append(f"  if ({test}) {{")
        why = cpp_string(f" is not a value of '{v.name}' (its type is {t})")
        out.append(f"    throw bt::InputError(tick_text() + j->dump() + {why});")
        out.append("  }")
        out.append("} else {")
        why = cpp_string(f"the sensed environment gives no value for '{v.name}' (its type is {t})")
        out.append(f"  throw bt::InputError(tick_text() + {why});")
        out.append("}")
    out.append("return e;")
    return out


# ---- layout: lines of at most LINE_LIMIT columns, broken as clang-format breaks them ----

LINE_LIMIT = 100
_OPEN, _CLOSE = "({[", ")}]"
_SEPARATORS = (", ", " || ", " && ", " + ", " ? ", " : ", " ")  # " ": between adjacent literals


def _scan(line: str) -> list[tuple[int, int, int]]:
    """(position, depth, kind) of brackets and separators outside literals; kind 0 opening,
    1 closing, 2 separator (the position is the separator's start)."""
    out = []
    depth = 0
    i = 0
    while i < len(line):
        c = line[i]
        if c in "\"'":
            j = i + 1
            while j < len(line) and line[j] != c:
                j += 2 if line[j] == "\\" else 1
            i = j + 1
            if c == '"' and line.startswith(' "', i):
                out.append((i, depth, 2))  # adjacent string literals: a place to break
            continue
        if line.startswith("//", i):
            break
        if c in _OPEN:
            out.append((i, depth, 0))
            depth += 1
        elif c in _CLOSE:
            depth -= 1
            out.append((i, depth, 1))
        else:
            for sep in _SEPARATORS[:-1]:
                if line.startswith(sep, i):
                    out.append((i, depth, 2))
                    break
        i += 1
    return out


def _groups(line: str) -> list[tuple[int, int, int, list[int]]]:
    """Bracket pairs as (open, close, depth, separator positions directly inside), the
    outermost first, then left to right."""
    marks = _scan(line)
    out = []
    for k, (pos, depth, kind) in enumerate(marks):
        if kind != 0:
            continue
        close = next((p for p, d, t in marks[k + 1:] if t == 1 and d == depth), None)
        if close is None:
            continue
        seps = [p for p, d, t in marks[k + 1:] if t == 2 and d == depth + 1 and p < close]
        out.append((pos, close, depth, seps))
    return sorted(out, key=lambda g: (g[2], g[0]))


def _pack(head: str, items: list[str], col: int) -> list[str]:
    """`head` then the items, as many per line as fit, continuation lines at column `col`."""
    lines: list[str] = []
    cur = head
    for item in items:
        text = item.strip()
        glue = "" if cur.endswith(tuple(_OPEN)) or not cur.strip() else " "
        if len(cur) + len(glue) + len(text) <= LINE_LIMIT or not cur.strip():
            cur += glue + text
        else:
            lines.append(cur)
            cur = " " * col + text
    lines.append(cur)
    return lines


def _split_literals(line: str, width: int = 48) -> str:
    """Long string literals as adjacent literals of at most `width` characters, cut at spaces."""
    def cut(mt: re.Match) -> str:
        body = mt.group(1)
        if len(body) <= width:
            return mt.group(0)
        parts, cur = [], ""
        for word in re.split(r"(?<= )", body):
            if cur and len(cur) + len(word) > width:
                parts.append(cur)
                cur = ""
            cur += word
        parts.append(cur)
        return " ".join(f'"{x}"' for x in parts)
    return re.sub(r'"((?:\\.|[^"\\])*)"', cut, line)


def _fit(line: str) -> list[str]:
    """`line` broken into lines of at most LINE_LIMIT columns where possible: of the ways to
    break at one bracket pair (items aligned after the bracket, items on the next lines
    indented by four, or the rest of the line after the bracket on the next line), the one
    giving the fewest lines, outer brackets and aligned layouts first on ties."""
    if len(line) <= LINE_LIMIT:
        return [line]
    if "'\"'" not in line:  # (a quote character literal would confuse the literal scan)
        line = _split_literals(line)
    indent = len(line) - len(line.lstrip(" "))
    best: list[str] | None = None
    for pos, _close, _depth, seps in _groups(line):
        if pos >= LINE_LIMIT - 1:
            continue
        head = line[:pos + 1]
        layouts = []
        if seps:
            items, start = [], pos + 1
            for sp in seps:
                sep = next(x for x in _SEPARATORS if line.startswith(x, sp))
                items.append(line[start:sp] + sep.rstrip())
                start = sp + len(sep)
            items.append(line[start:])
            if pos + 1 + max(len(x.strip()) for x in items) <= LINE_LIMIT:
                layouts.append(_pack(head, items, pos + 1))
            layouts.append([head] + _pack(" " * (indent + 4), items, indent + 4))
        layouts.append([head, " " * (indent + 4) + line[pos + 1:].lstrip()])
        for lines in layouts:
            if any(len(x) >= len(line) for x in lines):
                continue
            fitted = [x for ln in lines for x in _fit(ln)]
            if all(len(x) <= LINE_LIMIT for x in fitted) and (best is None or len(fitted) < len(best)):
                best = fitted
    return best if best is not None else [line]


def _trailing_comment(line: str) -> tuple[str, str] | None:
    """(code, comment) of a line with a `  // comment` after its code."""
    marks_end = None
    i = 0
    while i < len(line):
        c = line[i]
        if c in "\"'":
            j = i + 1
            while j < len(line) and line[j] != c:
                j += 2 if line[j] == "\\" else 1
            i = j + 1
            continue
        if line.startswith("  // ", i) and line[:i].strip():
            marks_end = i
            break
        i += 1
    if marks_end is None:
        return None
    return line[:marks_end], line[marks_end + 5:]


def layout(text: str) -> str:
    """Every line of generated C++ fitted into LINE_LIMIT columns: code broken after commas
    and operators (aligned after the open bracket, or indented by four), comments re-wrapped,
    a trailing comment that does not fit moved above its line."""
    out: list[str] = []
    for line in text.split("\n"):
        if len(line) <= LINE_LIMIT:
            out.append(line)
            continue
        stripped = line.lstrip(" ")
        pad = line[: len(line) - len(stripped)]
        if stripped.startswith("//"):
            marker = stripped.split(" ", 1)[0] + " "
            body = stripped[len(marker):]
            out += [pad + marker + ln for ln in textwrap.wrap(body, LINE_LIMIT - len(pad) - len(marker),
                                                                break_long_words=False,
                                                                break_on_hyphens=False)]
            continue
        split = _trailing_comment(line)
        if split is not None:
            code, comment = split
            out += [pad + "// " + ln for ln in textwrap.wrap(comment, LINE_LIMIT - len(pad) - 3,
                                                            break_long_words=False,
                                                            break_on_hyphens=False)]
            out += _fit(code)
            continue
        out += _fit(line)
    return "\n".join(out)


# ---- unsupported constructs -----------------------------------------------------------------


def unsupported(m: Mission) -> list[Diagnostic]:
    """Positioned diagnostics for what C++ int64 arithmetic cannot compute exactly."""
    diags = []

    def check_type(t, span, what):
        if isinstance(t, IntType) and (t.lo < INT64_MIN or t.hi > INT64_MAX):
            diags.append(Diagnostic("E190", f"{what} ranges over {t.lo}..{t.hi}, beyond the 64-bit "
                                    "integers of the C++ backend", span,
                                    "narrow the ranges of the variables involved"))

    for v in (*m.blackboard, *m.environment.vars):
        check_type(v.type, v.span, f"variable '{v.name}'")
    for d in (*m.checks, *m.actions):
        exprs = [d.expr] if isinstance(d, CheckDef) else [*_stmt_exprs(d.body), *_stmt_exprs(d.on_halt)]
        if isinstance(d, ActionDef):
            for v in d.locals:
                check_type(v.type, v.span, f"local '{v.name}'")
        for p in d.params:
            check_type(p.type, p.span, f"parameter '{p.name}'")
        for e in exprs:
            for x in walk(e):
                check_type(getattr(x, "type", None), getattr(x, "span", None), "an expression")
    return diags


# ---- emit -----------------------------------------------------------------------------------


def _runtime_source() -> str:
    return (resources.files("bt_dsl.codegen") / "runtime" / "bt_runtime.hpp").read_text(encoding="utf-8")


def emit(mission: Mission, options) -> dict[str, str]:
    """The files of the generated C++ project, by path relative to the output folder."""
    diags = unsupported(mission)
    if diags:
        raise BtError(diags)
    source = options.source_name if options.source_name != "<input>" else mission.source
    unit = Unit(mission, options.extra.get("namespace"))
    m = mission
    header = [f"// {ln}" for ln in header_lines(source, TARGET, m.overridden_consts)]
    consts = []
    for c in m.consts:
        t = c.type
        ctype = unit.ctype(t) if t is not None else "std::int64_t"  # type: ignore[arg-type]
        consts.append(ConstView(unit.consts[c.name], ctype, unit.value(c.value, t),  # type: ignore[arg-type]
                                comment_lines(doc_text(c.doc), "/// ")))
    enums = [EnumView(unit.enums[e.name], comment_lines(doc_text(e.doc), "/// "),
                      [(unit.members[(e.name, mem)], mem) for mem in e.members]) for e in m.enums]
    enum_names = [(ev.name, [(cpp, cpp_string(mem)) for cpp, mem in ev.members]) for ev in enums]

    def fields(decls) -> list[FieldView]:
        out = []
        for v in decls:
            note = str(v.type)
            doc = doc_text(v.doc).replace("\n", " ")
            out.append(FieldView(unit.ctype(v.type), unit.fields[v.name], unit.first_value(v),  # type: ignore[arg-type]
                                 f"{note}{': ' + doc if doc else ''}"))
        return out

    writers = [LeafWriter(unit, d) for d in (*m.checks, *m.actions)]
    leaf_views = {w.d.name: w.view() for w in writers}
    build, leaf_members = tree_lines(unit)
    leaf_ptrs = []
    for leaf in m.leaves:
        if leaf.path in leaf_members:
            leaf_ptrs.append((leaf_views[leaf.definition].cls, leaf_members[leaf.path], leaf.path))
    replay = [lv for lv in leaf_views.values() if lv.hooks]
    view = dict(
        header=header,
        version=__version__,
        source=source,
        mission=m.name,
        mission_doc=comment_lines(doc_text(m.doc), "// "),
        ns=unit.namespace,
        guard="BT_MISSION_" + re.sub(r"[^A-Za-z0-9]", "_", unit.namespace).upper() + "_HPP",
        consts=consts,
        enums=enums,
        enum_names=enum_names,
        environment=fields(m.environment.vars),
        blackboard=fields(m.blackboard),
        leaves=list(leaf_views.values()),
        build=build,
        leaf_ptrs=leaf_ptrs,
        json_paths=[cpp_string(json_text(n.path)) for n in m.nodes],  # type: ignore[attr-defined]
        observation=observation_lines(unit, leaf_views, leaf_members),
        init=init_lines(unit, leaf_views, leaf_members),
        env=env_lines(unit),
        replay=replay,
        cpp_string=cpp_string,
        node_count=len(m.nodes),
        project=re.sub(r"[^A-Za-z0-9_]", "_", unit.namespace),
    )
    return {
        "CMakeLists.txt": render("cpp/CMakeLists.txt.j2", **view),
        "bt_runtime.hpp": _runtime_source(),
        "mission.hpp": layout(render("cpp/mission.hpp.j2", **view)),
        "mission.cpp": layout(render("cpp/mission.cpp.j2", **view)),
        "main.cpp": layout(render("cpp/main.cpp.j2", **view)),
    }
