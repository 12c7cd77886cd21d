"""The in-face routine f(end) − f(start), the singular interpolant's angle, and path rows."""

from __future__ import annotations

import numpy as np
import pytest

from planner import dec
from planner.constraints import (
    LevelSet,
    Polyline,
    StripeAlignment,
    face_difference,
    point_on_edge,
)
from planner.constraints.points import cycle_coefficients, knoppel_angle
from planner.constraints.system import compile_system
from planner.mesh.generate import cylinder
from planner.mesh.record import build_mesh


def test_face_difference_is_exact_for_linear_functions():
    m = cylinder(6, 7, jitter=0.4, seed=3)
    rng = np.random.default_rng(0)
    a = rng.normal(size=3)
    fv = m.vertices @ a + 0.7
    sigma = dec.d0(m) @ fv
    for f in rng.integers(0, m.n_faces, 25):
        b0, b1 = rng.dirichlet(np.ones(3), 2)
        edges, coefs = face_difference(m, int(f), b0, b1)
        x = m.vertices[m.faces[f]]
        exact = (b1 @ x - b0 @ x) @ a
        assert coefs @ sigma[edges] == pytest.approx(exact, abs=1e-12)


def _worked_example():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.3, 1, 0], [1.2, 1.1, 0]], dtype=float)
    m = build_mesh(V, np.array([[0, 1, 2], [1, 3, 2]]))
    f = 0.37 * V[:, 0] + V[:, 1]
    return m, f, dec.d0(m) @ f


def test_worked_example_planner_math_section_4():
    # p0 on (0,2) t=.35, p1 on (1,2) t=.6, p2 on (1,3) t=.25 (t = weight on the higher id)
    m, f, sigma = _worked_example()
    pts = (point_on_edge(m, 0, 2, 0.35), point_on_edge(m, 1, 2, 0.6), point_on_edge(m, 1, 3, 0.25))
    system = compile_system(m, [LevelSet(Polyline(pts), 0.0, "course", "ls")], "course", 1.0)
    row = system.row_labels.index("ls: ∫γσ = 0")
    value = float((system.A @ sigma)[row])
    assert value == pytest.approx(0.27465, abs=5e-6)  # true f(p2) − f(p0); printed formula: −
    pos = [p.b @ m.vertices[m.faces[p.face]] for p in pts]
    assert value == pytest.approx((0.37 * pos[2][0] + pos[2][1]) - (0.37 * pos[0][0] + pos[0][1]),
                                  abs=1e-12)


def test_worked_example_brush_on_the_level_set():
    m, _, sigma = _worked_example()
    pts = (point_on_edge(m, 0, 2, 0.35), point_on_edge(m, 1, 2, 0.0254),
           point_on_edge(m, 1, 3, 0.0161))
    system = compile_system(m, [StripeAlignment(Polyline(pts), "course", "brush")], "course", 1.0)
    rows = [i for i, lab in enumerate(system.row_labels) if lab.startswith("brush")]
    assert len(rows) == 2
    # t values are rounded to 3-4 digits in the note, so the residuals are small, not zero
    assert np.abs(system.A[rows] @ sigma).max() < 2e-4
    moved = (pts[0], point_on_edge(m, 1, 2, 0.2), pts[2])
    system = compile_system(m, [StripeAlignment(Polyline(moved), "course", "brush")], "course",
                            1.0)
    assert np.abs(system.A[rows] @ sigma).max() > 0.05


def test_knoppel_angle_corners_edges_and_rays():
    assert knoppel_angle(np.array([1.0, 0, 0])) == pytest.approx(0.0)
    assert knoppel_angle(np.array([0, 1.0, 0])) == pytest.approx(1 / 3)
    assert knoppel_angle(np.array([0, 0, 1.0])) == pytest.approx(2 / 3)
    for t in np.linspace(0.05, 0.95, 7):  # linear along each edge
        assert knoppel_angle(np.array([1 - t, t, 0])) == pytest.approx(t / 3)
        assert knoppel_angle(np.array([0, 1 - t, t])) == pytest.approx((1 + t) / 3)
        assert knoppel_angle(np.array([t, 0, 1 - t])) == pytest.approx((2 + t) / 3)
    c = np.full(3, 1 / 3)
    e = np.array([0.3, 0.7, 0.0])
    for rho in (0.2, 0.5, 0.9):  # constant along a ray from the barycentre
        assert knoppel_angle(c + rho * (e - c)) == pytest.approx(knoppel_angle(e))


def test_singular_coefficients_agree_with_regular_ones_at_the_corners_and_edge_ij():
    for b in (np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]),
              np.array([0.4, 0.6, 0.0])):
        np.testing.assert_allclose(cycle_coefficients(b, True), cycle_coefficients(b, False),
                                   atol=1e-12)


def _wrap(x, P):
    return (x + P / 2) % P - P / 2


def test_singular_interior_value_does_not_depend_on_the_corner_called_i():
    V = np.array([[0, 0, 0], [1, 0, 0], [0.2, 0.9, 0]], dtype=float)
    mA = build_mesh(V, np.array([[0, 1, 2]]))
    mB = build_mesh(V, np.array([[1, 2, 0]]))
    P = 0.7
    rng = np.random.default_rng(2)
    sigma = rng.normal(size=3)
    sigma[mA.edge_id(0, 2)[0]] = 0.0
    D = (dec.d1(mA) @ sigma)[0]
    e02, s02 = mA.edge_id(2, 0)
    sigma[e02] += s02 * (P - D)  # now d1σ = P: index +1
    assert (dec.d1(mA) @ sigma)[0] == pytest.approx(P)
    e01, s01 = mA.edge_id(0, 1)
    worst_singular = worst_regular = 0.0
    for b in rng.dirichlet(np.ones(3), 30):
        bB = b[[1, 2, 0]]  # the same point in face (1, 2, 0)
        for singular in (True, False):
            eA, cA = face_difference(mA, 0, np.eye(3)[0], b, singular)
            eB, cB = face_difference(mB, 0, np.eye(3)[0], bB, singular)
            a = cA @ sigma[eA]  # f(q) − f(vertex 0)
            bb = cB @ sigma[eB] + s01 * sigma[e01]  # f(q) − f(vertex 1) + f(1) − f(0)
            gap = abs(_wrap(a - bb, P))
            if singular:
                worst_singular = max(worst_singular, gap)
            else:
                worst_regular = max(worst_regular, gap)
    assert worst_singular < 1e-12
    assert worst_regular > 0.05  # the linear formula is not consistent on a singular face
