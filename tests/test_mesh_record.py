"""Mesh record and DEC identities on generated and shared meshes."""

from __future__ import annotations

import numpy as np
import pytest

from planner import dec
from planner.mesh.generate import cap, curved_cylinder, cylinder
from planner.mesh.record import build_mesh

MESHES = {
    "cylinder": lambda: cylinder(12, 9, jitter=0.3),
    "curved": lambda: curved_cylinder(9, 6),
    "cap": lambda: cap(6, 12),
}


@pytest.mark.parametrize("name", MESHES)
def test_d1_d0_is_zero(name):
    m = MESHES[name]()
    assert abs(dec.d1(m) @ dec.d0(m)).max() == 0.0


@pytest.mark.parametrize("name", MESHES)
def test_stokes_faces_equal_boundary_loops(name):
    m = MESHES[name]()
    rng = np.random.default_rng(1)
    sigma = rng.normal(size=m.n_edges)
    lhs = (dec.d1(m) @ sigma).sum()
    rhs = sum(loop.integral(sigma) for loop in m.loops)
    assert lhs == pytest.approx(rhs, abs=1e-10)


def test_euler_characteristic_and_loops():
    m = cylinder(27, 10)
    assert (m.n_vertices, m.n_faces) == (270, 520)
    assert m.n_vertices - m.n_edges + m.n_faces == 0  # annulus
    assert [len(lp.vertices) for lp in m.loops] == [10, 10]
    assert m.loops[0].length == pytest.approx(10 * 2 * np.sin(np.pi / 10))
    c = cap(6, 12)
    assert len(c.loops) == 1 and c.n_vertices - c.n_edges + c.n_faces == 1  # disc


def test_outward_normals_and_induced_orientation():
    m = cylinder(5, 8)
    n, _ = dec.face_normals(m)
    centroids = m.vertices[m.faces].mean(1)
    radial = centroids.copy()
    radial[:, 2] = 0
    assert (np.einsum("ij,ij->i", n, radial) > 0).all()
    # induced orientation (surface on the left, seen from outside): the bottom rim runs CCW seen
    # from +z and the top rim CW, so the angle form integrates to +2π and −2π
    theta = np.arctan2(m.vertices[:, 1], m.vertices[:, 0])
    d = theta[m.edges[:, 1]] - theta[m.edges[:, 0]]
    angle_form = (d + np.pi) % (2 * np.pi) - np.pi
    top = max(m.loops, key=lambda lp: lp.centroid[2])
    bottom = min(m.loops, key=lambda lp: lp.centroid[2])
    assert bottom.integral(angle_form) == pytest.approx(2 * np.pi)
    assert top.integral(angle_form) == pytest.approx(-2 * np.pi)


def test_cotan_laplacian_kills_linear_functions_in_a_plane():
    rng = np.random.default_rng(0)
    g = np.array([[x, y, 0.0] for y in range(5) for x in range(5)], dtype=float)
    g[:, :2] += rng.uniform(-0.2, 0.2, (25, 2)) * np.array([[0 < i % 5 < 4 and 0 < i // 5 < 4]
                                                              for i in range(25)])
    faces = []
    for y in range(4):
        for x in range(4):
            i = y * 5 + x
            faces += [(i, i + 1, i + 6), (i, i + 6, i + 5)]
    m = build_mesh(g, np.array(faces))
    L = dec.laplacian(m)
    u = 0.7 * g[:, 0] - 1.3 * g[:, 1]
    interior = [i for i in range(25) if 0 < i % 5 < 4 and 0 < i // 5 < 4]
    assert np.abs((L @ u)[interior]).max() < 1e-12
    assert np.abs(L @ np.ones(25)).max() < 1e-12
    # symmetric PSD
    dense = L.toarray()
    assert np.allclose(dense, dense.T) and np.linalg.eigvalsh(dense).min() > -1e-12


def test_edge_id_directions():
    m = cylinder(3, 4)
    i, j = m.edges[5]
    assert m.edge_id(int(i), int(j)) == (5, 1)
    assert m.edge_id(int(j), int(i)) == (5, -1)
    with pytest.raises(KeyError):
        m.edge_id(0, 11)
