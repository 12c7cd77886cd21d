"""The suite's material is in the repository: the generated meshes are what their generator
writes, every bundled file is listed in tests/data/README.md, and the default run never reads
../shared (a test that asks for it must be marked corpus; conftest enforces it)."""

from __future__ import annotations

import importlib.util

import pytest
from material import DATA, MESHES


def _make_meshes():
    spec = importlib.util.spec_from_file_location("make_meshes", DATA / "make_meshes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", sorted(_make_meshes().GENERATED))
def test_generated_meshes_are_what_the_generator_writes(name):
    assert (MESHES / name).read_text(encoding="utf-8") == _make_meshes().obj_text(name)


def test_every_bundled_file_has_its_provenance():
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    files = [p for p in DATA.rglob("*") if p.is_file() and p.suffix in (".obj", ".txt")]
    assert len(files) >= 10
    for p in files:
        # listed by name, or by the brace pattern of the planned cactus graphs
        assert p.name in readme or p.name.startswith("schedule-cactus-p0"), p
