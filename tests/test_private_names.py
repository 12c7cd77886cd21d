"""No module uses another module's private names (issue 16: a newcomer changes a module's
insides without breaking others): no ``from x import _name`` of this project's packages, and
no ``module._name`` on a module imported by name, in the product, the tests or the
benchmarks. A name another module needs is public, with a docstring."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OURS = ("planner", "drivers", "simulators", "station", "benchmarks", "tests")
FOLDERS = ("planner", "drivers", "simulators", "station", "benchmarks", "tests")


def private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def uses_of_private_names(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found, modules = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            ours = node.level > 0 or (node.module or "").split(".")[0] in OURS
            for alias in node.names if ours else ():
                if private(alias.name):
                    found.append(f"{node.lineno}: from {'.' * node.level}{node.module or ''} "
                                 f"import {alias.name}")
                else:
                    modules.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in OURS:
                    modules.add(alias.asname or alias.name.split(".")[0])
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and private(node.attr)
                and isinstance(node.value, ast.Name) and node.value.id in modules):
            found.append(f"{node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_the_check_finds_a_private_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from planner.s2 import strategy\nfrom planner.trace.tracer import _join\n"
                   "x = strategy._Mover\nfrom numpy import _core\n")
    assert uses_of_private_names(bad) == ["2: from planner.trace.tracer import _join",
                                          "3: strategy._Mover"]


def test_no_private_names_cross_modules():
    found = [f"{path.relative_to(ROOT)}:{use}"
             for folder in FOLDERS for path in sorted((ROOT / folder).rglob("*.py"))
             if ".venv" not in path.parts for use in uses_of_private_names(path)]
    assert not found, "private names used from another module:\n" + "\n".join(found)
