"""Import-layer contract: planner → drivers → simulators → station, never upward."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["planner", "drivers", "simulators", "station"]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_no_layer_imports_a_higher_one():
    violations = []
    for rank, layer in enumerate(LAYERS):
        forbidden = set(LAYERS[rank + 1:])
        for path in sorted((ROOT / layer).rglob("*.py")):
            bad = _imports(path) & forbidden
            if bad:
                violations.append(f"{path.relative_to(ROOT)} imports {', '.join(sorted(bad))}")
    assert not violations, "layer contract broken:\n" + "\n".join(violations)


def test_contract_sees_every_layer():
    for layer in LAYERS:
        assert (ROOT / layer / "__init__.py").is_file(), f"{layer} is not a package"
