"""Loop facts of the shared meshes match ../shared/meshes/README.md."""

from __future__ import annotations

import numpy as np
import pytest

from planner.mesh.facts import mesh_facts
from planner.mesh.load import load_mesh
from planner.mesh.validate import NoBoundaryError

# file: (V, F, vertices per loop) from the README table (sock2.obj after merging UV seams and
# triangulating its quads: the same counts as its triangulated copy)
TABLE = {
    "misc-cactus.obj": (391, 736, [16, 16, 16]),
    "derived/bunny-open-base.obj": (2956, 5826, [84]),
    "sock2.obj": (847, 1672, [20]),
    "derived/sock2-tri.obj": (847, 1672, [20]),
    "hemisphere-bff.obj": (2051, 4000, [100]),
    "generated/cylinder-27x10.obj": (270, 520, [10, 10]),
    "generated/curved-cylinder-9x6.obj": (54, 96, [6, 6]),
    "generated/hemisphere-7x32.obj": (224, 384, [32, 32]),
}


@pytest.mark.parametrize("name", TABLE)
def test_counts_and_loops(shared, name):
    facts = mesh_facts(load_mesh(shared / "meshes" / name))
    V, F, loops = TABLE[name]
    assert (facts["vertices"], facts["faces"]) == (V, F)
    assert sorted(lp["vertices"] for lp in facts["loops"]) == loops
    assert [lp["id"] for lp in facts["loops"]] == list(range(len(loops)))


def test_cylinder_loop_lengths_and_centroids(shared):
    facts = mesh_facts(load_mesh(shared / "meshes" / "generated" / "cylinder-27x10.obj"))
    side = 2 * np.sin(np.pi / 10)  # radius 1, 10 vertices per ring
    for lp in facts["loops"]:
        assert lp["length"] == pytest.approx(10 * side)
        assert np.allclose(lp["centroid"][:2], 0, atol=1e-9)
    assert sorted(round(lp["centroid"][2], 6) for lp in facts["loops"]) == [0.0, 6.0]


def test_hemisphere_rim(shared):
    facts = mesh_facts(load_mesh(shared / "meshes" / "hemisphere-bff.obj"))
    (rim,) = facts["loops"]
    assert rim["length"] == pytest.approx(2 * np.pi * 0.5, rel=1e-3)  # radius 0.5


def test_closed_bunny_says_how_to_open_it(shared):
    with pytest.raises(NoBoundaryError, match="bunny-open-base"):
        load_mesh(shared / "meshes" / "bunny-autoknit-closed.obj")
