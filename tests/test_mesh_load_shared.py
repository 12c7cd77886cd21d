"""Loop facts of the bundled test meshes (tests/data/README.md), and of the optional ../shared
corpus (its README's table) when it is present."""

from __future__ import annotations

import numpy as np
import pytest
from material import MESHES

from planner.mesh.facts import mesh_facts
from planner.mesh.load import load_mesh
from planner.mesh.validate import NoBoundaryError

# file: (V, F, vertices per loop)
BUNDLED = {
    "misc-cactus.obj": (391, 736, [16, 16, 16]),
    "hemisphere-bff.obj": (2051, 4000, [100]),
    "cylinder-27x10.obj": (270, 520, [10, 10]),
    "curved-cylinder-9x6.obj": (54, 96, [6, 6]),
    "hemisphere-7x32.obj": (224, 384, [32, 32]),
}
# ../shared/meshes (sock2.obj after merging UV seams and triangulating its quads: the same
# counts as its triangulated copy)
CORPUS = {
    "derived/bunny-open-base.obj": (2956, 5826, [84]),
    "sock2.obj": (847, 1672, [20]),
    "derived/sock2-tri.obj": (847, 1672, [20]),
}


def _check(path, V, F, loops):
    facts = mesh_facts(load_mesh(path))
    assert (facts["vertices"], facts["faces"]) == (V, F)
    assert sorted(lp["vertices"] for lp in facts["loops"]) == loops
    assert [lp["id"] for lp in facts["loops"]] == list(range(len(loops)))


@pytest.mark.parametrize("name", BUNDLED)
def test_counts_and_loops(name):
    _check(MESHES / name, *BUNDLED[name])


@pytest.mark.corpus
@pytest.mark.parametrize("name", CORPUS)
def test_corpus_counts_and_loops(shared, name):
    _check(shared / "meshes" / name, *CORPUS[name])


def test_cylinder_loop_lengths_and_centroids():
    facts = mesh_facts(load_mesh(MESHES / "cylinder-27x10.obj"))
    side = 2 * np.sin(np.pi / 10)  # radius 1, 10 vertices per ring
    for lp in facts["loops"]:
        assert lp["length"] == pytest.approx(10 * side)
        assert np.allclose(lp["centroid"][:2], 0, atol=1e-9)
    assert sorted(round(lp["centroid"][2], 6) for lp in facts["loops"]) == [0.0, 6.0]


def test_hemisphere_rim():
    facts = mesh_facts(load_mesh(MESHES / "hemisphere-bff.obj"))
    (rim,) = facts["loops"]
    assert rim["length"] == pytest.approx(2 * np.pi * 0.5, rel=1e-3)  # radius 0.5


@pytest.mark.corpus
def test_closed_bunny_says_how_to_open_it(shared):
    with pytest.raises(NoBoundaryError, match="bunny-open-base"):
        load_mesh(shared / "meshes" / "bunny-autoknit-closed.obj")
