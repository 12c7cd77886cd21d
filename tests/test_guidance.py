"""Guidance forms (Eqn. 3): gradient exactness, ω = d0(g·x) for uniform ∇h, loop integrals."""

from __future__ import annotations

import numpy as np
import pytest

from planner import dec
from planner.guidance import face_gradients, guidance_forms, unit_fields
from planner.mesh.generate import cap, curved_cylinder, cylinder
from planner.mesh.grid import planar_grid
from planner.timefunction import harmonic_time


def _plane(n: int = 6, seed: int = 0):
    return planar_grid(n, 0.25, seed)


def test_gradient_is_exact_for_linear_functions_on_a_curved_surface():
    m = curved_cylinder(9, 6)
    a = np.array([0.3, -1.2, 0.7])
    g = face_gradients(m, m.vertices @ a)
    n, _ = dec.face_normals(m)
    tangential = a - np.einsum("ij,j->i", n, a)[:, None] * n  # a projected onto each face
    assert np.abs(g - tangential).max() < 1e-12


def test_uniform_gradient_gives_exact_closed_forms():
    m = _plane()
    a = np.array([0.8, 0.6, 0.0]) * 2.5
    oc, ow = guidance_forms(m, m.vertices @ a)
    g = a / np.linalg.norm(a)
    rot = np.cross([0.0, 0.0, 1.0], g)  # +90° about the outward normal +z
    assert np.allclose(rot, [-0.6, 0.8, 0.0])
    assert np.abs(oc - dec.d0(m) @ (m.vertices @ g)).max() < 1e-12
    assert np.abs(ow - dec.d0(m) @ (m.vertices @ rot)).max() < 1e-12  # boundary edges too
    assert np.abs(dec.d1(m) @ oc).max() < 1e-12


def test_wale_form_winds_once_around_each_loop_of_a_tube():
    m = cylinder(14, 40, radius=1.0, height=3.0, jitter=0.3)
    loops = sorted(m.loops, key=lambda lp: lp.centroid[2])
    h = harmonic_time(m, [loops[0].id], [loops[-1].id])
    oc, ow = guidance_forms(m, h)
    # J = N×: ∇h is up, N radial, so ω_w runs clockwise seen from +z; the bottom loop's induced
    # orientation is CCW (−length) and the top loop's CW (+length)
    bottom, top = loops[0].integral(ow), loops[-1].integral(ow)
    assert bottom == pytest.approx(-loops[0].length, rel=1e-3)
    assert top == pytest.approx(loops[-1].length, rel=1e-3)
    assert abs(loops[0].integral(oc)) < 1e-2 * loops[0].length


def test_unit_length_and_orthogonality():
    m = cap(6, 16)
    h = harmonic_time(m, [0], end_vertex=m.n_vertices - 1)
    g, gr, flat = unit_fields(m, h)
    n, _ = dec.face_normals(m)
    assert not flat.any()
    assert np.allclose(np.linalg.norm(g, axis=1), 1) and np.allclose(np.linalg.norm(gr, axis=1), 1)
    assert np.abs(np.einsum("ij,ij->i", g, gr)).max() < 1e-12
    assert np.abs(np.einsum("ij,ij->i", g, n)).max() < 1e-12


def test_flat_faces_get_no_direction_and_do_not_halve_their_neighbours():
    m = _plane(4)
    h = m.vertices[:, 0].copy()
    f0 = m.faces[0]
    h[f0] = h[f0[0]]  # make face 0 flat, its neighbours still slope
    g, _, flat = unit_fields(m, h)
    assert flat[0] and (g[0] == 0).all() and flat.sum() == 1
    oc, _ = guidance_forms(m, h)
    for e in m.face_edges[0]:
        other = [f for f in m.edge_faces[e] if f not in (-1, 0)]
        if other:
            i, j = m.edges[e]
            assert oc[e] == pytest.approx(g[other[0]] @ (m.vertices[j] - m.vertices[i]))
