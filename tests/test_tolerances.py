"""Numerical tolerances of the planner are named once per package, in its ``tolerances.py``
(issue 16): no other planner module writes a bare tolerance literal (a float with a negative
exponent such as ``1e-9``, or a positive float below 1e-3 spelled out, such as ``0.0001``),
and every constant of a ``tolerances.py`` carries a comment saying its units and why.

Literals are found by Python's tokenizer, so docstrings and comments may quote numbers.
"""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

import pytest

PLANNER = Path(__file__).resolve().parents[1] / "planner"
# Packages whose tolerances other helpers are moving at the same time (issue 16): they follow
# the same pattern, and the lead empties this tuple once their branches are merged.
NOT_YET_CHECKED: tuple[str, ...] = ()
SMALLEST_SPELLED_OUT = 1e-3  # a float below this (and > 0) written out is a tolerance too


def bare_tolerances(source: str) -> list[tuple[int, str]]:
    """(line, text) of every float literal in ``source`` that reads as a tolerance: a
    negative exponent, or a positive value below ``SMALLEST_SPELLED_OUT``."""
    found = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type != tokenize.NUMBER:
            continue
        text = tok.string.lower().replace("_", "")
        if text.endswith("j"):
            continue
        negative_exponent = "e-" in text
        try:
            value = float(text)
        except ValueError:  # an integer in another base (0x…, 0o…)
            continue
        if negative_exponent or 0.0 < value < SMALLEST_SPELLED_OUT:
            found.append((tok.start[0], tok.string))
    return found


def _checked_modules() -> list[Path]:
    return sorted(p for p in PLANNER.rglob("*.py")
                  if p.name != "tolerances.py"
                  and p.relative_to(PLANNER).parts[0] not in NOT_YET_CHECKED)


def test_the_scanner_finds_literals_and_skips_strings_and_comments():
    src = ('"""Docstring quoting 1e-9."""\n'
           "x = 1e-12  # 1e-6 in a comment\n"
           "y = f(2.5e-3, 0.0001, 0.5, 1e3, 10, 0x10, 1E-7j)\n"
           "z = '1e-4'\n")
    assert bare_tolerances(src) == [(2, "1e-12"), (3, "2.5e-3"), (3, "0.0001")]


def test_no_bare_tolerance_literals_outside_the_tolerances_modules():
    modules = _checked_modules()
    assert len(modules) > 50  # the walk found the planner
    offenders = [f"{p.relative_to(PLANNER.parent)}:{line}: {text}"
                 for p in modules for line, text in bare_tolerances(p.read_text("utf-8"))]
    assert not offenders, ("bare tolerance literals; name each once, with its units and why, in "
                           "its package's tolerances.py:\n" + "\n".join(offenders))


def _tolerance_modules() -> list[Path]:
    return sorted(PLANNER.rglob("tolerances.py"))


@pytest.mark.parametrize("path", _tolerance_modules(),
                         ids=lambda p: str(p.relative_to(PLANNER.parent)))
def test_every_named_tolerance_has_a_comment_and_is_exported(path):
    source = path.read_text("utf-8")
    lines = source.splitlines()
    tree = ast.parse(source)
    names = []
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant) \
                and isinstance(node.value.value, float):
            (target,) = node.targets
            assert isinstance(target, ast.Name) and target.id.isupper(), target
            names.append(target.id)
            above = lines[node.lineno - 2].strip() if node.lineno >= 2 else ""
            assert above.startswith("#") or "#" in lines[node.lineno - 1], \
                f"{path.name}: {target.id} has no comment (units and why that size)"
    exported = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                    and getattr(n.targets[0], "id", None) == "__all__")
    assert set(names) <= set(exported), set(names) - set(exported)


def test_the_named_values_are_the_ones_the_modules_use():
    """The old names stay importable from where they were, with their values."""
    from planner import dec, guidance, pipeline
    from planner.constraints import points
    from planner.mesh import load, validate
    from planner.trace import relax, texture, tracer

    assert (dec.WEIGHT_FLOOR, guidance.GRADIENT_FLOOR) == (1e-3, 1e-8)
    assert (pipeline.INTEGRALITY_TOL, pipeline.CLOSURE_TOL) == (1e-9, 1e-6)
    assert (points.BARY_TOL, load.MERGE_TOLERANCE, validate.AREA_TOLERANCE) == \
        (1e-12, 1e-9, 1e-14)
    assert (texture.LEVEL_MARGIN, texture.MIN_CLEARANCE, texture.RESIDUAL_TOL) == \
        (1e-4, 1e-6, 1e-6)
    assert (tracer.MERGE_TOL, relax.MATCH_TOL) == (1e-7, 1e-6)
