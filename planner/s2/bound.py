"""A lower bound for S2's many-integer problem that sees the integrality (the relaxation does not).

Problem (``planner.constraints``): ``min Σ_e w_e (σ_e − ω_e)²`` s.t. ``A σ + C k = b``, k integer,
``w_e > 0``. With a free integer on every face the continuous relaxation drops every face row and
returns ~0, which says nothing. This bound keeps the face rows' integrality instead and drops the
coupling between faces:

* **Pinned edges.** A row with one edge and no integer fixes that edge (boundary alignment
  ``σ_e = 0``); its energy ``w_e (v_e − ω_e)²`` is paid in full and the edge is a constant in the
  face rows below.
* **One face alone.** Face row f reads ``a·σ = b_f + P k`` (``a`` = ±1 on the face's edges, the
  sign of d1) with k free, or ``= b_f`` for a given index. Writing ``σ = ω + δ`` on its free edges,
  ``a·δ`` must equal ``−t_f`` modulo P (exactly, for a given index), where ``t_f`` is the row's
  residual at ω. The cheapest δ doing that costs ``r_f² / Σ_e a_e²/w_e`` (Cauchy–Schwarz), with
  ``r_f = dist(t_f, P Z)`` (or ``|t_f|``).
* **Sharing edges.** A free edge lies in at most ``m_e ≤ 2`` face rows. Weighting face f's cost by
  ``θ_f = 1 / max_{e∈f} m_e`` gives ``Σ_f θ_f Σ_{e∈f} w_e δ_e² ≤ Σ_e w_e δ_e²``, so
  ``pinned + Σ_f θ_f cost_f`` is a valid lower bound of every feasible point.

Every other row (paths, cycles, wale closure) is dropped, which only lowers the bound. Units: P is
the form's period (a length), energies are in the units of ``Σ w σ²``.

``relaxation_bound`` is the other valid bound S2 reports: the continuous relaxation (every
integer real, helix cycles imposed as rows ``∮_γ σ = 0``); ~0 with a free index on every face.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.constraints import EqualitySystem
from planner.mesh.record import Mesh
from planner.s2.cycles import HelixCycle
from planner.s2.tolerances import EXTENT_PAD
from planner.solve import ConstrainedLeastSquares
from planner.solve.relaxed import fixed_rows


def _face_parts(system: EqualitySystem, omega: np.ndarray, w: np.ndarray, n_faces: int
                ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(energy of the pinned edges, t (F,) face-row residuals at ω with the pins in, pinned (E,)
    mask, has_int (F,) whether the face's index is a free integer)."""
    A = system.A.tocsr()
    if np.any(w <= 0):
        raise ValueError("the bound needs positive weights (use planner.dec.energy_weights)")
    has_int = np.zeros(system.n_rows, dtype=bool)
    has_int[system.integer_rows] = True
    nnz = np.diff(A.indptr)
    pinned = np.full(A.shape[1], np.nan)
    for r in np.nonzero((nnz == 1) & ~has_int)[0]:
        e = A.indices[A.indptr[r]]
        if np.isnan(pinned[e]):
            pinned[e] = system.b[r] / A.data[A.indptr[r]]
    is_pinned = ~np.isnan(pinned)
    d = np.where(is_pinned, pinned - omega, 0.0)
    t = A[:n_faces] @ np.where(is_pinned, pinned, omega) - system.b[:n_faces]
    return float(np.sum(w * d * d)), t, is_pinned, has_int[:n_faces]


def region_bound(mesh: Mesh, system: EqualitySystem, omega: np.ndarray, weights: np.ndarray,
                 labels: np.ndarray) -> float:
    """The bound for a partition of the faces into regions (``labels`` (F,), any integers)."""
    omega = np.asarray(omega, dtype=float)
    w = np.asarray(weights, dtype=float)
    return _region_bound(mesh, system, w, labels,
                         _face_parts(system, omega, w, mesh.n_faces))


def _region_bound(mesh: Mesh, system: EqualitySystem, w: np.ndarray, labels: np.ndarray,
                  parts: tuple[float, np.ndarray, np.ndarray, np.ndarray]) -> float:
    """``region_bound`` with the face parts (``_face_parts``) given: they do not depend on
    the partition, so ``multiscale_bound`` computes them once for all its partitions."""
    F = mesh.n_faces
    pinned_energy, t, is_pinned, free_face = parts
    _, lab = np.unique(np.asarray(labels), return_inverse=True)
    n = int(lab.max()) + 1 if F else 0
    tsum = np.bincount(lab, t, minlength=n)
    free_region = np.bincount(lab, free_face.astype(float), minlength=n) > 0
    P = system.period
    r = np.where(free_region, np.abs(tsum - P * np.rint(tsum / P)), np.abs(tsum))
    ef = mesh.edge_faces
    left, right = ef[:, 0], ef[:, 1]
    inner = (left >= 0) & (right >= 0)
    la = np.where(left >= 0, lab[np.maximum(left, 0)], -1)
    lb = np.where(right >= 0, lab[np.maximum(right, 0)], -1)
    border = ~is_pinned & (~inner | (la != lb))  # free edges left in the region's row sum
    spread = np.zeros(n)
    shared = np.zeros(n, dtype=bool)  # a border edge also borders another region
    for side in (la, lb):
        m = border & (side >= 0)
        spread += np.bincount(side[m], 1.0 / w[m], minlength=n)
        shared |= np.bincount(side[m & inner], minlength=n) > 0
    share = np.where(shared, 0.5, 1.0)
    ok = spread > 0
    return pinned_energy + float(np.sum(share[ok] * r[ok] ** 2 / spread[ok]))


def face_separable_bound(system: EqualitySystem, omega: np.ndarray, weights: np.ndarray,
                         mesh: Mesh) -> float:
    """The bound with every face its own region."""
    return region_bound(mesh, system, omega, weights, np.arange(mesh.n_faces))


def multiscale_bound(mesh: Mesh, system: EqualitySystem, omega: np.ndarray,
                     weights: np.ndarray, levels: int = 12) -> float:
    """The best region bound over grid partitions of the face centroids (cell sizes from the
    median edge length up to the mesh's size, each also shifted by half a cell): every one is a
    valid bound, so their maximum is."""
    c = mesh.vertices[mesh.faces].mean(axis=1)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    lo, hi = float(np.median(lengths)), float(np.ptp(c, axis=0).max()) + EXTENT_PAD
    omega = np.asarray(omega, dtype=float)
    w = np.asarray(weights, dtype=float)
    parts = _face_parts(system, omega, w, mesh.n_faces)
    best = _region_bound(mesh, system, w, np.arange(mesh.n_faces), parts)
    for size in np.geomspace(lo, hi, levels):
        for shift in (0.0, 0.5):
            cells = np.floor((c - c.min(axis=0)) / size + shift).astype(np.int64)
            # one integer key per cell, in the lexicographic order of (x, y, z): the labels
            # of ``np.unique(cells, axis=0)``, whose row sort took 90 % of the bound
            dims = cells.max(axis=0) + 1
            key = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
            labels = np.unique(key, return_inverse=True)[1].ravel()
            best = max(best, _region_bound(mesh, system, w, labels, parts))
    return best


def relaxation_bound(system: EqualitySystem, omega: np.ndarray, weights: np.ndarray,
                     cycles: list[HelixCycle]) -> float:
    """Continuous relaxation: every integer real, the helix cycles as rows ∮_γ σ = 0."""
    rows = fixed_rows(system)
    blocks = [system.A[rows]]
    rhs = [system.b[rows]]
    n = system.A.shape[1]
    for c in cycles:
        blocks.append(sp.csr_matrix((c.signs, (np.zeros(len(c.edges), dtype=np.int64),
                                               c.edges)), shape=(1, n)))
        rhs.append(np.zeros(1))
    A = sp.vstack(blocks).tocsr()
    if A.shape[0] == 0:
        return 0.0
    sigma, _ = ConstrainedLeastSquares(A, weights).solve(omega, np.concatenate(rhs))
    d = sigma - omega
    return float(d @ (weights * d))
