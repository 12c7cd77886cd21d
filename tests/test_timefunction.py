"""Harmonic time function: boundary values, harmonicity, the cap's end vertex, bad choices."""

from __future__ import annotations

import numpy as np
import pytest
from material import MESHES

from planner.dec import laplacian
from planner.mesh.generate import cap, cylinder
from planner.timefunction import TimeFunctionError, harmonic_time


def bottom_top(m):
    loops = sorted(m.loops, key=lambda lp: lp.centroid[2])
    return loops[0].id, loops[-1].id


def test_straight_cylinder_time_is_linear_in_height():
    m = cylinder(12, 9, height=4.0)
    b, t = bottom_top(m)
    h = harmonic_time(m, [b], [t])
    assert np.abs(h - m.vertices[:, 2] / 4.0).max() < 1e-10


def test_reversed_choice_gives_one_minus_h():
    m = cylinder(10, 8, jitter=0.4)
    b, t = bottom_top(m)
    assert np.abs(harmonic_time(m, [b], [t]) + harmonic_time(m, [t], [b]) - 1).max() < 1e-10


def test_boundary_values_and_harmonic_elsewhere():
    m = cylinder(10, 8, jitter=0.4)
    b, t = bottom_top(m)
    h = harmonic_time(m, [b], [t])
    assert (h[m.loops[b].vertices] == 0).all() and (h[m.loops[t].vertices] == 1).all()
    interior = np.setdiff1d(np.arange(m.n_vertices),
                            np.r_[m.loops[b].vertices, m.loops[t].vertices])
    r = laplacian(m) @ h
    assert np.abs(r[interior]).max() < 1e-10
    assert np.abs(r[m.loops[b].vertices]).max() > 1e-3  # the fixed rows carry the flux


def test_free_loop_is_neumann():
    from planner.mesh.load import load_mesh

    m = load_mesh(MESHES / "misc-cactus.obj")
    h = harmonic_time(m, [0], [1])
    fixed = np.r_[m.loops[0].vertices, m.loops[1].vertices]
    free = np.setdiff1d(np.arange(m.n_vertices), fixed)
    assert np.abs((laplacian(m) @ h)[free]).max() < 1e-9
    free_loop = m.loops[2].vertices
    assert 0 < h[free_loop].min() and h[free_loop].max() < 1


def test_cap_ends_at_its_pole():
    m = cap(8, 24)
    pole = int(np.argmax(m.vertices[:, 2]))
    h = harmonic_time(m, [0], end_vertex=pole)
    assert h[pole] == 1 and (h[m.loops[0].vertices] == 0).all()
    # rotationally symmetric mesh: h depends on the ring only and rises towards the pole
    rings = h[:-1].reshape(8, 24)
    assert np.ptp(rings, axis=1).max() < 1e-10
    assert (np.diff(rings[:, 0]) > 0).all() and rings[-1, 0] < 1


@pytest.mark.parametrize("kwargs, words", [
    (dict(start_loops=[5], end_loops=[1]), "start loop 5 does not exist"),
    (dict(start_loops=[0], end_loops=[7]), "end loop 7 does not exist"),
    (dict(start_loops=[0], end_loops=[0]), "both a start and an end loop"),
    (dict(start_loops=[0]), "no end given"),
    (dict(start_loops=[], end_loops=[1]), "no start loop"),
    (dict(start_loops=[0, 0], end_loops=[1]), "given twice"),
    (dict(start_loops=[0], end_loops=[1], end_vertex=3), "not both"),
    (dict(start_loops=[0], end_vertex=10_000), "end vertex 10000 does not exist"),
    (dict(start_loops=[0], end_vertex=0), "lies on a start loop"),
])
def test_bad_choices_are_named(kwargs, words):
    m = cylinder(6, 8)
    with pytest.raises(TimeFunctionError, match=words):
        harmonic_time(m, **kwargs)
