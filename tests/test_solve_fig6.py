"""Paper Fig. 6, traced: a +1/−1 course pair on a cylinder gives a helical row; a level-set
constraint or a stripe alignment constraint joining the pair removes it (S1, fixed indices).
Helix-freeness is checked on the traced knit graph (row digraph, planner.knitgraph.helix)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import (
    ConstraintSet,
    FaceIndex,
    LevelSet,
    Polyline,
    StripeAlignment,
    VertexPath,
    point_on_edge,
)
from planner.knitgraph.helix import find_helices
from planner.mesh.generate import cylinder
from planner.solve import solve_s1
from planner.trace import trace_knitgraph

RINGS, AROUND, HEIGHT = 61, 24, 6.0
R1, R2, COL = 20, 30, 6  # +1 face in band R1, −1 face in band R2, both in column COL
PC, PW = 0.46, 0.4


def face_id(band: int, col: int, second: bool = False) -> int:
    return 2 * (band * AROUND + col) + int(second)


@pytest.fixture(scope="module")
def tube():
    m = cylinder(RINGS, AROUND, height=HEIGHT)
    x = m.vertices
    i, j = m.edges.T
    dth = (np.arctan2(x[j, 1], x[j, 0]) - np.arctan2(x[i, 1], x[i, 0]) + np.pi) % (2 * np.pi)
    return m, x[j, 2] - x[i, 2], -(dth - np.pi), x[:, 2] / HEIGHT


PAIR = (FaceIndex(face_id(R1, COL), 1, name="plus"),
        FaceIndex(face_id(R2, COL, True), -1, name="minus"))


def _trace(tube, extra):
    m, wc, ww, h = tube
    s = solve_s1(m, wc, ww, ConstraintSet((*PAIR, *extra)), PC, PW)
    assert s.course.max_residual <= 1e-9 * PC and s.course.proven_optimal
    tr = trace_knitgraph(m, s.course.sigma, s.wale.sigma, PC, PW, h)
    return tr, find_helices(tr.graph, tr.row_ends)


def _crossings(m, start_uv, end_uv):
    """Edge crossings of a straight segment in the (column, ring) chart, in order."""
    n_rings = m.n_vertices // AROUND
    uv = np.column_stack([np.tile(np.arange(AROUND), n_rings),
                          np.repeat(np.arange(n_rings), AROUND)]).astype(float)
    p, q = np.asarray(start_uv), np.asarray(end_uv)
    hits = []
    for i, j in m.edges:
        a, b = uv[i], uv[j]
        if abs(a[0] - b[0]) > 1:
            continue
        M = np.column_stack([q - p, a - b])
        if abs(np.linalg.det(M)) > 1e-12:
            s, t = np.linalg.solve(M, a - p)
            if 0 < s < 1 and 0 <= t <= 1:
                hits.append((s, int(i), int(j), float(t)))
    return tuple(point_on_edge(m, i, j, t) for _, i, j, t in sorted(hits))


def test_unconstrained_pair_is_helical(tube):
    tr, helices = _trace(tube, ())
    assert len(helices) == 1
    assert helices[0].birth_faces or helices[0].death_faces


def test_level_set_constraint_removes_the_helix(tube):
    gamma = VertexPath(((R1 + 1) * AROUND + COL + 1, R2 * AROUND + COL + 1))
    tr, helices = _trace(tube, (LevelSet(gamma, 0.0, name="join"),))
    assert helices == []
    assert tr.graph.n > 150


def test_stripe_alignment_constraint_removes_the_helix(tube):
    m = tube[0]
    pts = _crossings(m, (COL + 2 / 3, R1 + 1 / 3), (COL + 1 / 3, R2 + 2 / 3))
    tr, helices = _trace(tube, (StripeAlignment(Polyline(pts), name="brush"),))
    assert helices == []
    assert tr.graph.n > 150
