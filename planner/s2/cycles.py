"""Helix-elimination cycles built from a helix's birth and death faces (Remark 2, automated).

For a helical stripe born at face a and dying at face b, take the time level
``h* = ½(h(a) + h(b))`` (face values are corner means) and the region R = the face-connected
component of ``{f : h_f < h*}`` that holds the lower of the two faces. Its border inside the
mesh, ``γ = ∂R ∖ ∂M`` in the induced orientation of R, is a set of mesh-edge cycles that
roughly follow the h-isocontour between a and b and separate them locally (the paper's Fig. 7
cycle, snapped to edges). With σ_c = 0 on ∂M, Stokes gives ``∮_γ σ_c = P Σ_{f∈R} k_f``, so the
constraint ``∮_γ σ_c = 0`` is the integer condition ``Σ_{f∈R} k_f = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from planner.mesh.record import Mesh


@dataclass
class HelixCycle:
    region: np.ndarray  # (F,) bool: R
    edges: np.ndarray  # edge ids of γ = ∂R ∖ ∂M
    signs: np.ndarray  # ±1: canonical edge along γ's induced orientation or against it
    loops: list[list[int]]  # γ as closed vertex cycles
    level: float  # h*
    birth: int
    death: int
    separates: bool  # whether exactly one of birth/death lies in R

    def integral(self, sigma: np.ndarray) -> float:
        return float(np.dot(self.signs, sigma[self.edges]))


def face_time(mesh: Mesh, time: np.ndarray) -> np.ndarray:
    return np.asarray(time, dtype=float)[mesh.faces].mean(axis=1)


def face_adjacency(mesh: Mesh) -> sp.csr_matrix:
    ef = mesh.edge_faces
    inner = (ef >= 0).all(axis=1)
    a, b = ef[inner, 0], ef[inner, 1]
    n = mesh.n_faces
    return sp.csr_matrix((np.ones(len(a)), (a, b)), shape=(n, n))


def helix_cycle(mesh: Mesh, time: np.ndarray, birth: int, death: int) -> HelixCycle:
    hf = face_time(mesh, time)
    lo, hi = (birth, death) if hf[birth] <= hf[death] else (death, birth)
    level = 0.5 * (hf[lo] + hf[hi])
    below = hf < level
    below[lo] = True
    adj = face_adjacency(mesh)
    keep = np.nonzero(below)[0]
    sub = adj[keep][:, keep]
    _, lab = connected_components(sub, directed=False)
    region = np.zeros(mesh.n_faces, dtype=bool)
    region[keep[lab == lab[np.searchsorted(keep, lo)]]] = True
    return region_cycle(mesh, region, float(level), birth, death)


def region_cycle(mesh: Mesh, region: np.ndarray, level: float, birth: int = -1,
                 death: int = -1) -> HelixCycle:
    """The cycle ``γ = ∂R ∖ ∂M`` of a face region R, in R's induced orientation (birth and
    death −1 for a cycle that no helix asked for, e.g. a band border)."""
    ef = mesh.edge_faces
    inner = (ef >= 0).all(axis=1)
    left_in = np.where(ef[:, 0] >= 0, region[np.maximum(ef[:, 0], 0)], False)
    right_in = np.where(ef[:, 1] >= 0, region[np.maximum(ef[:, 1], 0)], False)
    border = inner & (left_in != right_in)
    edges = np.nonzero(border)[0]
    # the left face runs i→j: γ follows R's induced orientation, so +1 where R is on the left
    signs = np.where(left_in[edges], 1.0, -1.0)
    separates = birth >= 0 and death >= 0 and bool(region[birth] != region[death])
    return HelixCycle(region, edges, signs, _loops(mesh, edges, signs), float(level), birth,
                      death, separates)


def _loops(mesh: Mesh, edges: np.ndarray, signs: np.ndarray) -> list[list[int]]:
    nxt: dict[int, list[int]] = {}
    for e, s in zip(edges, signs, strict=True):
        i, j = (int(v) for v in mesh.edges[e])
        a, b = (i, j) if s > 0 else (j, i)
        nxt.setdefault(a, []).append(b)
    loops = []
    while nxt:
        start = min(nxt)
        loop = [start]
        v = start
        while True:
            outs = nxt.get(v)
            if not outs:
                break
            w = outs.pop()
            if not outs:
                del nxt[v]
            if w == start:
                break
            loop.append(w)
            v = w
        loops.append(loop)
    return loops
