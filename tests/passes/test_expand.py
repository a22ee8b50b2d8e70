"""Tree expansion: node names, unique paths, subtree copies, and how specs name nodes."""

from __future__ import annotations

import pytest

import bt_dsl
from bt_dsl.model import Composite, Decorator, Leaf, LeafKind, NodeRef, Parallel, walk

HEAD = """environment { seen: bool }
check Seen = seen
action Go { return success | running }
check AtLeast(k: int 0..3) = k > 0
"""


def paths(source: str) -> list[str]:
    return [n.path for n in bt_dsl.load(HEAD + source).nodes]


def test_names_are_aliases_written_names_or_kinds():
    assert paths("tree sequence(memory) { Seen  Go as moving  selector(reactive) pick { Seen }"
                 "  parallel(success_on_one) { Go }  inverter { Seen }  retry(2) patient { Go } }") == [
        "sequence", "sequence/Seen", "sequence/moving", "sequence/pick", "sequence/pick/Seen",
        "sequence/parallel", "sequence/parallel/Go", "sequence/inverter", "sequence/inverter/Seen",
        "sequence/patient", "sequence/patient/Go"]


def test_fallback_is_named_selector():
    assert paths("tree fallback(reactive) { Seen }") == ["selector", "selector/Seen"]


def test_siblings_with_one_name_are_numbered():
    assert paths("tree sequence(memory) r { Seen  Seen  Go  Seen  sequence(memory) {}  sequence(memory) {} }") == [
        "r", "r/Seen", "r/Seen_2", "r/Go", "r/Seen_3", "r/sequence", "r/sequence_2"]


def test_numbering_is_per_parent():
    assert paths("tree sequence(memory) r { sequence(memory) a { Seen Seen }  sequence(memory) b { Seen } }") == [
        "r", "r/a", "r/a/Seen", "r/a/Seen_2", "r/b", "r/b/Seen"]


def test_each_subtree_insertion_is_a_separate_copy():
    src = ("subtree look = sequence(reactive) { Seen  Go }\n"
           "subtree named = selector(memory) body { Go }\n"
           "tree sequence(memory) r { look  look  look as third  named  named as other }")
    assert paths(src) == [
        "r", "r/look", "r/look/Seen", "r/look/Go", "r/look_2", "r/look_2/Seen", "r/look_2/Go",
        "r/third", "r/third/Seen", "r/third/Go", "r/body", "r/body/Go", "r/other", "r/other/Go"]
    m = bt_dsl.load(HEAD + src)
    gos = [n for n in m.nodes if isinstance(n, Leaf) and n.definition == "Go"]
    assert len(gos) == 5 and len({n.path for n in gos}) == 5


def test_subtrees_nest():
    src = ("subtree inner = sequence(memory) { Seen }\nsubtree outer = selector(memory) { inner  inner }\n"
           "tree sequence(memory) r { outer }")
    assert paths(src) == ["r", "r/outer", "r/outer/inner", "r/outer/inner/Seen",
                          "r/outer/inner_2", "r/outer/inner_2/Seen"]


def test_a_leaf_subtree_and_a_leaf_root():
    assert paths("subtree one = Go\ntree sequence(memory) r { one  one as two }") == ["r", "r/one", "r/two"]
    assert paths("tree Seen") == ["Seen"]
    assert paths("tree Seen as top") == ["top"]


def test_leaves_carry_kind_definition_and_arguments():
    m = bt_dsl.load(HEAD + "const K = 2\ntree sequence(memory) r { AtLeast(K + 1) as three  Go }")
    three, go = m.node_by_path["r/three"], m.node_by_path["r/Go"]
    assert (three.kind, three.definition, three.args) == (LeafKind.CHECK, "AtLeast", (("k", 3),))
    assert (go.kind, go.definition, go.args) == (LeafKind.ACTION, "Go", ())


def test_decorator_counts_and_parallel_selection_are_kept():
    m = bt_dsl.load(HEAD + "const N = 3\ntree parallel(success_on_selected: g, synchronise) p {"
                    " repeat(N) g { Go }  timeout(2) { Seen } }")
    p = m.root
    assert isinstance(p, Parallel) and p.selected == ("g",) and p.synchronise
    rep, tmo = p.children
    assert isinstance(rep, Decorator) and rep.count_value == 3
    assert isinstance(tmo, Decorator) and tmo.count_value == 2


def test_memory_flags_are_kept():
    m = bt_dsl.load(HEAD + "tree sequence(memory) { selector(reactive) { Seen } }")
    outer, inner = m.root, m.root.children[0]
    assert isinstance(outer, Composite) and outer.memory and not inner.memory


SPEC_TREE = ("tree selector(reactive) root {\n  sequence(memory) a { Seen  Go }\n"
             "  sequence(memory) b { Seen }\n  sequence(memory) root { Go }\n}\n")


def _bound(spec_expr: str) -> list[str]:
    m = bt_dsl.load(HEAD + SPEC_TREE + f"invariant i: {spec_expr}\n")
    return [r.path for r in walk(m.specs[0].formula) if isinstance(r, NodeRef)]


@pytest.mark.parametrize("written,path", [
    ("Go", None), ("a.Go", "root/a/Go"), ("root.a.Go", "root/a/Go"), ("b.Seen", "root/b/Seen"),
    ("b", "root/b"), ("root.root.Go", "root/root/Go"), ("root.root", "root/root"), ("root", "root"),
])
def test_specs_name_nodes_by_a_unique_trailing_part_or_the_whole_path(written, path):
    if path is None:
        diags = bt_dsl.check(HEAD + SPEC_TREE + f"invariant i: {written}.active\n")
        assert [d.code for d in diags] == ["E132"]
        return
    assert _bound(f"{written}.active") == [path]


def test_fair_constraints_bind_node_references_too():
    m = bt_dsl.load(HEAD.replace("environment { seen: bool }", "environment { seen: bool  fair f: a.Go.success }")
                    + SPEC_TREE)
    assert [r.path for r in walk(m.environment.fairs[0].expr) if isinstance(r, NodeRef)] == ["root/a/Go"]


def test_numbered_names_never_collide_with_written_ones():
    m = bt_dsl.load(HEAD + "tree sequence(memory) r { Seen  Seen  Seen as Seen_2 }")
    assert len({n.path for n in m.nodes}) == len(m.nodes)
    assert [n.path for n in m.nodes] == ["r", "r/Seen", "r/Seen_3", "r/Seen_2"]
