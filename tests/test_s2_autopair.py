"""Automatic S1 pairing: Reeb distances, matching, level-set joins, S1 solve."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import LevelSet
from planner.guidance import guidance_forms
from planner.mesh.generate import curved_cylinder, cylinder
from planner.s2 import S2Error
from planner.s2.autopair import auto_pair_s1, pair_singular_faces, reeb_distances
from planner.timefunction import harmonic_time


def _tube_faces():
    mesh = cylinder(rings=21, around=16, radius=1, height=4)
    h = harmonic_time(mesh, [0], [1])
    c = mesh.vertices[mesh.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])

    def at(z, a):
        return int(np.argmin((c[:, 2] - z) ** 2 + np.angle(np.exp(1j * (ang - a))) ** 2))

    return mesh, h, at


def test_reeb_distance_is_the_height_difference_on_a_tube():
    mesh, h, at = _tube_faces()
    a, same, up = at(1.0, 0.0), at(1.0, np.pi), at(3.0, 0.0)
    d = reeb_distances(mesh, h, np.array([a]), np.array([same, up]))[0]
    assert d[0] < 0.1 * d[1]  # opposite sides at one height: close on the Reeb graph
    assert d[1] == pytest.approx(0.5, abs=0.05)  # h = z / 4, so Δh = 0.5


def test_pairs_match_by_height_not_by_3d_distance():
    mesh, h, at = _tube_faces()
    k = np.zeros(mesh.n_faces, dtype=int)
    p_low, p_high = at(1.0, 0.0), at(3.0, 0.0)
    m_low, m_high = at(1.0, np.pi), at(3.0, np.pi)  # far across the tube, but level
    k[[p_low, p_high]] = 1
    k[[m_low, m_high]] = -1
    pairs, dist = pair_singular_faces(mesh, h, k)
    assert sorted(pairs) == sorted([(p_low, m_low), (p_high, m_high)])
    assert max(dist) < 0.1
    k[m_high] = 0
    with pytest.raises(S2Error, match="sum to \\+1"):
        pair_singular_faces(mesh, h, k)


def test_auto_pair_on_the_curved_cylinder_is_knittable():
    mesh = curved_cylinder(rings=9, around=6)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    res = auto_pair_s1(mesh, oc, ow, None, 0.35, 0.35, time=h)
    assert res.check.ok, res.check.lines()
    assert len(res.pairs) >= 3
    kc = res.solution.course.k_faces
    assert all(kc[a] == 1 and kc[b] == -1 for a, b in res.pairs)
    apart = sum(not set(mesh.faces[a]) & set(mesh.faces[b]) for a, b in res.pairs)
    assert sum(isinstance(c, LevelSet) for c in res.constraints.entries) == apart
    assert res.check.open_rows == len(res.pairs)  # one short row per pair
    assert res.solution.course.proven_optimal
    with pytest.raises(S2Error, match="unknown source"):
        auto_pair_s1(mesh, oc, ow, None, 0.35, 0.35, time=h, source="user")
