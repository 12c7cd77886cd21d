"""Level pairs (``planner.s2.level_pairs``): every candidate is a short row — its two ends
at one arc height, 1–4 periods apart, signs kept — and faces already singular are skipped.
The mover is a stand-in scoring a move by its length (S2's own is exercised by the S2 tests)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.mesh.generate import cylinder
from planner.s2.level_pairs import ALONG, LEVEL, level_candidates
from planner.s2.mover import Move, Pick


@dataclass
class _Form:
    free: np.ndarray

    def faces(self, k: np.ndarray) -> np.ndarray:
        return k.copy()


class _Mover:
    """Energy of a state with the pair added: the pair's length (shorter rows cheaper)."""

    def __init__(self, n_faces: int, centroid: np.ndarray):
        self.form = _Form(np.ones(n_faces, dtype=bool))
        self.k = np.zeros(n_faces, dtype=np.int64)
        self.energy = 100.0
        self.centroid = centroid

    def best(self, moves: list[Move], cycles) -> Pick | None:
        if not moves:
            return None
        e = [float(np.linalg.norm(np.subtract(*self.centroid[list(m.change)]))) for m in moves]
        i = int(np.argmin(e))
        return Pick(moves[i], 0, e[i], (0, 0, e[i]))


def test_cancelled_pairs_come_back_level_and_in_reach():
    m = cylinder(30, 24, radius=3.0, height=10.0)
    centroid = m.vertices[m.faces].mean(axis=1)
    height = centroid[:, 2]  # the arc height of a straight tube
    P = 0.8
    mover = _Mover(m.n_faces, centroid)
    lower = int(np.argmin(np.abs(height - 4.0)))
    # the other end 2 periods straight up: the vertical pair S2 cancelled (it makes a helix)
    upper = int(np.argmin(np.linalg.norm(centroid - (centroid[lower] + [0, 0, 2 * P]), axis=1)))
    busy_a, busy_b = int(np.argmin(np.abs(height - 7.0))), int(np.argmin(np.abs(height - 8.0)))
    mover.k[busy_a] = 1  # a face singular again since: that pair is not offered
    removed = [{lower: 1, upper: -1}, {busy_a: -1, busy_b: 1}]
    free = np.ones(m.n_faces, dtype=bool)
    out = level_candidates(mover, removed, height, centroid, free, P)
    assert len(out) == 1
    (a, sa), (b, sb) = out[0].items()
    assert sorted((sa, sb)) == [-1, 1] and (lower in out[0] or upper in out[0])
    assert abs(height[a] - height[b]) <= LEVEL * P
    assert ALONG[0] * P <= np.linalg.norm(centroid[a] - centroid[b]) <= ALONG[1] * P
    # the kept end keeps its own sign
    kept = lower if lower in out[0] else upper
    assert out[0][kept] == removed[0][kept]


def test_no_level_face_in_reach_gives_no_candidate():
    m = cylinder(30, 24, radius=3.0, height=10.0)
    centroid = m.vertices[m.faces].mean(axis=1)
    mover = _Mover(m.n_faces, centroid)
    a, b = 0, m.n_faces - 1
    free = np.zeros(m.n_faces, dtype=bool)
    free[[a, b]] = True  # nothing else may hold an index
    assert level_candidates(mover, [{a: 1, b: -1}], centroid[:, 2], centroid, free, 0.8) == []
