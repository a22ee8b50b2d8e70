"""Name resolution and the static rules: who may read what, choice labels, every error at
once, and no duplicate or cascading diagnostic for one mistake."""

from __future__ import annotations

import pytest

import bt_dsl
from bt_dsl.model import Assign, ConstRef, EnumLit, Return, choices_of, walk

BASE = """enum Phase { search, track }
blackboard { n: int 0..3 = 0  p: Phase = search }
environment { e: bool  level: int 0..2 }
"""


def codes(source: str) -> list[str]:
    return [d.code for d in bt_dsl.check(source)]


def shown(source: str) -> str:
    return "\n".join(d.render(source) for d in bt_dsl.check(source)) or "(none)"


@pytest.mark.parametrize("where,text,code", [
    ("a constant", "const K = n + 1\ncheck C = n == 0\ntree C", "E150"),
    ("a type bound", "blackboard { m: int 0..n = 0 }\ncheck C = m == 0\ntree C", "E150"),
    ("a leaf argument", "check At(k: int 0..3) = n >= k\ntree At(n)", "E150"),
    ("a decorator count", "check C = n > 0\ntree repeat(level) { C }", "E150"),
    ("a local's initial value", "action A writes n { var t: int 0..3 = n  n := t  return success }\ntree A", "E150"),
    ("an assume", "environment { assume a: e or n > 0 }\ncheck C = e\ntree C", "E121"),
    ("an action, undeclared", "action A writes p { if e { p := track }  return success }\ntree A", "E124"),
    ("a check, a node", "check Seen = e\ncheck C = Seen.active\ntree sequence(memory) { Seen C }", "E131"),
    ("the update, a node", "environment { f: bool = false  update { f := C.active } }\ncheck C = f\ntree C", "E131"),
    ("an action, a status", "action A { if running == running { return success }  return failure }\ntree A", "E131"),
    ("an invariant, a parameter", "check At(k: int 0..3) = n >= k\ntree At(1)\ninvariant i: k > 0", "E102"),
    ("a spec, a local", "action A writes n { var t: bool = false  t := true  return success }\ntree A\ninvariant i: t", "E102"),
])
def test_each_context_reads_only_what_it_may(where, text, code):
    got = set(codes(BASE + text))
    if code is None:
        assert got and all(c.startswith("E") for c in got), shown(BASE + text)
    else:
        assert code in got, f"{where}:\n{shown(BASE + text)}"


def test_what_each_context_may_read_loads():
    text = BASE + """const K = 2
check At(k: int 0..3) = n >= k and k <= K and p != track and e
environment { fair f: At.success or level > 0  assume a: e or level < 2 }
action Step(d: int 0..1) reads e, level writes n {
  var t: int 0..3 = K
  if e and level > 0 { n := min(n + d, 3) }
  t := min(t + 1, 3)
  return success
}
tree sequence(memory) { At(K)  Step(1) }
invariant i: n <= 3 and At.active -> e
"""
    assert bt_dsl.check(text) == [], shown(text)


def test_lookup_order_local_parameter_variable_constant_member():
    text = BASE + """const K = 1
check C(K2: int 0..3) = K2 == K and p == search
action A writes n { var n: int 0..3 = 0  n := 2  return success }
tree sequence(memory) { C(1)  A }
"""
    m = bt_dsl.load(text)
    a = m.action_defs["A"]
    assert a.body[0].scope.value == "local"  # the local hides the variable (W205 warns)
    assert "W205" in codes(text)
    refs = list(walk(m.check_defs["C"].expr))
    assert any(isinstance(r, ConstRef) and r.name == "K" for r in refs)
    assert any(isinstance(r, EnumLit) and r.member == "search" and not r.qualified for r in refs)


def test_choice_labels_are_the_target_then_numbered_and_status_for_returns():
    m = bt_dsl.load(BASE + """action A reads e writes n, p {
  n := {1, 2}
  if e { n := 0..3 } else { p := any }
  n := any
  return success | running
}
environment { x: int 0..2 = 0  update { x := {0, 1}  if e { x := any } } }
tree A
invariant i: x >= 0
""")
    labels = [s.value.label if isinstance(s, Assign) else s.label for s in choices_of(m.action_defs["A"].body)]
    assert labels == ["n", "n.2", "p", "n.3", "status"]
    env = [s.value.label for s in choices_of(m.environment.update)]
    assert env == ["x", "x.2"]
    assert all(not s.label for s in m.action_defs["A"].body if isinstance(s, Return) and len(s.statuses) == 1)


def test_all_errors_are_reported_at_once_sorted_by_position():
    text = BASE + """check C = nn == 0
action A writes n { m := 1  return success }
check D = p == Phase.serch
tree sequence(memory) { C  A  D  Nope }
ltl l: G Nope.active
"""
    diags = bt_dsl.check(text)
    assert [d.code for d in diags] == ["E102", "E102", "E104", "E102", "E133"], shown(text)
    assert [d.span.line for d in diags] == sorted(d.span.line for d in diags)


# ---- one mistake, one diagnostic (regressions) ----

def test_enum_constants_are_allowed():
    m = bt_dsl.load(BASE + "const START = Phase.track\nconst OTHER = search\n"
                    "blackboard { q: Phase = START }\ncheck C = q == START or q == OTHER\ntree C\n")
    assert m.const_values == {"START": "track", "OTHER": "search"}
    assert m.variables["q"].init.expr.value == "track"


def test_a_repeated_enum_member_is_one_e101():
    assert codes("enum E2 { a, b, a }\nblackboard { x: E2 = a }\ncheck C = x == b\ntree C\n") == ["E101"]


def test_a_duplicate_variable_does_not_change_the_first_ones_type():
    assert codes(BASE + "environment { n: bool }\ncheck C = n == 0\ntree C\n") == ["E101"]


def test_an_empty_range_choice_is_an_error():
    for text in ("action A writes n { n := 3..1  return success }\ntree A",
                 "blackboard { m: int 0..3 = 2..1 }\ncheck C = m == 0\ntree C"):
        assert codes(BASE + text) == ["E107"], shown(BASE + text)


def test_dead_code_is_found_in_every_branch():
    text = BASE + "action A reads e writes n {\n  if e { n := 1 } else { return success  n := 2 }\n  return failure\n}\ntree A\n"
    diags = bt_dsl.check(text)
    assert [(d.code, d.span.line, d.span.col) for d in diags] == [("E126", 5, 42)], shown(text)


@pytest.mark.parametrize("text,code", [
    ("check At(k: int 0..3) = n >= k\ntree At(n)", "E150"),
    ("check At(k: int 0..3) = n >= k\ntree At(1 div 0)", "E151"),
    ("const Z = 4 div 0\ncheck C = n == 0\ntree C", "E151"),
    ("check C = n == 0\ntree inverter(on_success) { C }", "E115"),
])
def test_one_mistake_gives_one_diagnostic(text, code):
    assert codes(BASE + text) == [code], shown(BASE + text)


# ---- one mistake, one diagnostic (these were front-end bugs) ----

def test_a_variable_in_a_constant_is_e150():
    assert codes(BASE + "const K = n + 1\ncheck C = n == K\ntree C\n") == ["E150"]


@pytest.mark.parametrize("text,line", [
    ("enum Dir { N, E, S, W }\nenvironment { d: Dir }\ncheck West = d == W\ntree West", 1),
    ("blackboard { count: int 0..3 = 0 }\ncheck C = count > 0\ntree C", 1),
    ("environment { seen: bool }\naction timeout { return success }\ntree sequence(memory) { timeout }", 2),
])
def test_a_keyword_used_as_a_name_is_reported_at_its_declaration(text, line):
    diags = bt_dsl.check(text + "\n")
    assert diags and diags[0].span.line == line and "reserved" in diags[0].message, shown(text)


def test_an_unknown_type_gives_one_diagnostic():
    assert codes("blackboard { n: integer = 0 }\ncheck C = n == 0\ntree C\n") == ["E102"]


def test_a_repeated_parameter_gives_one_diagnostic():
    assert codes(BASE + "check C(a: int 0..3, a: int 0..3) = n == a\ntree C(1, 2)\n") == ["E101"]
