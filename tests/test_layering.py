"""The import rules of the architecture hold (docs/architecture.md):

- nothing but the front end imports lark; nothing but `verify` imports pysmt;
- backends import no other backend and neither the parser nor pysmt;
- the interpreter, checker, backends and simulator do not import the front end or the CLI;
- only the CLI prints (no `print(` in library code outside `cli/`, the generated code's
  templates and runtime files excepted).
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIRS = {"bt_dsl": ROOT / "bt_dsl", "bt_dsl.backends": ROOT / "backends",
                "bt_dsl.codegen": ROOT / "codegen", "bt_dsl.grammar": ROOT / "grammar"}


def _modules():
    for pkg, folder in PACKAGE_DIRS.items():
        for path in sorted(folder.rglob("*.py")):
            if "templates" in path.parts or "runtime" in path.parts:
                continue
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            yield ".".join([pkg, *parts]), path


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


MODULES = list(_modules())


def _top(name: str) -> str:
    return name.split(".")[0]


@pytest.mark.parametrize("module,path", MODULES, ids=[m for m, _ in MODULES])
def test_import_rules(module, path):
    imports = _imports(path)
    problems = []
    for imp in sorted(imports):
        if _top(imp) == "lark" and not module.startswith("bt_dsl.frontend"):
            problems.append("imports lark (only bt_dsl.frontend may)")
        if _top(imp) == "pysmt" and not module.startswith("bt_dsl.verify"):
            problems.append("imports pysmt (only bt_dsl.verify may)")
        if module.startswith("bt_dsl.backends."):
            if imp.startswith("bt_dsl.backends.") and imp != module:
                problems.append(f"backend imports another backend: {imp}")
            if imp.startswith(("bt_dsl.frontend", "bt_dsl.cli", "bt_dsl.verify", "bt_dsl.interp", "bt_dsl.sim")):
                problems.append(f"backend imports {imp}")
        readers = ("bt_dsl.interp", "bt_dsl.verify", "bt_dsl.backends", "bt_dsl.sim", "bt_dsl.codegen",
                   "bt_dsl.model", "bt_dsl.passes")
        if module.startswith(readers) and imp.startswith(("bt_dsl.frontend", "bt_dsl.cli", "bt_dsl.api")):
            problems.append(f"reads below the model but imports {imp}")
        if module.startswith("bt_dsl.model") and imp.startswith(("bt_dsl.passes", "bt_dsl.interp")):
            problems.append(f"the model imports {imp}")
    assert not problems, f"{path.relative_to(ROOT)}: " + "; ".join(problems)


@pytest.mark.parametrize("module,path", MODULES, ids=[m for m, _ in MODULES])
def test_only_the_cli_prints(module, path):
    if module.startswith("bt_dsl.cli") or module == "bt_dsl.__main__":
        return
    tree = ast.parse(path.read_text(encoding="utf-8"))
    calls = [n.lineno for n in ast.walk(tree)
             if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "print"]
    assert not calls, f"{path.relative_to(ROOT)} prints at lines {calls}; only bt_dsl/cli prints"
