"""Local refinement of stripe indices: greedy energy-decreasing moves on one factorisation.

The Knöppel start puts the singular faces where the phase winds, which is close to but not at
the minimum of the S2 energy ``Σ_e w_e (σ_e − ω_e)²`` with the integers fixed: on the wale form
it leaves clusters (several decreases crowding one height, so the wales converge between them)
and adjacent ±1 dipoles that only distort the field. Each round here scores, for every singular
face f with index s, the moves "index s from f to a face g sharing an edge with f" and, where
such a g holds −s, "cancel the pair", exactly on the mover's factorisation
(``Δσ = sP(z_g − z_f)``, see ``strategy._Mover``), after pruning the moves whose linear
energy term shows they cannot gain and keeping the ``KEEP`` best by that term (``_prune``).
It then applies the best improving move per
face, in order of gain, skipping moves that touch a face within ``SPACING`` rings of an already
moved one (so the batch's pairwise interaction is small); the batch is kept only if its exact
energy is lower, else the single best move is applied. Rounds repeat until no move gains more
than ``MIN_GAIN`` of the energy or ``rounds`` is reached. Indices therefore walk downhill by one
ring per round, never onto faces the caller marks immovable (user placements, faces singular in
the other form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from planner.mesh.record import Mesh

MIN_GAIN = 1e-4  # relative energy decrease below which a move is not worth making
KEEP = 3  # candidate moves per singular face that get exact scores (3 edge neighbours: all)
SPACING = 2  # face rings kept between the faces moved in one batch


@dataclass
class RefineLog:
    rounds: int
    moves: int
    cancellations: int
    energy_before: float
    energy_after: float


def face_neighbours(mesh: Mesh, by_vertex: bool = False) -> sp.csr_matrix:
    """(F, F) boolean: faces sharing an edge (or, ``by_vertex``, a vertex), diagonal included."""
    n = mesh.n_faces
    if by_vertex:
        inc = sp.csr_matrix((np.ones(3 * n), (np.repeat(np.arange(n), 3), mesh.faces.ravel())),
                            shape=(n, mesh.n_vertices))
        return (inc @ inc.T).astype(bool).tocsr()
    ef = mesh.edge_faces[(mesh.edge_faces >= 0).all(axis=1)]
    a = np.concatenate([ef[:, 0], ef[:, 1], np.arange(n)])
    b = np.concatenate([ef[:, 1], ef[:, 0], np.arange(n)])
    return sp.csr_matrix((np.ones(len(a), dtype=bool), (a, b)), shape=(n, n))


def refine_indices(mover, movable: np.ndarray, nbr: sp.csr_matrix, rounds: int = 8
                   ) -> RefineLog:
    """Walk the mover's face indices downhill (module docstring); ``movable`` (F,) says which
    faces may receive or lose an index. Changes ``mover`` in place."""
    form = mover.c
    P = form.P
    e0 = mover.energy
    far = nbr
    for _ in range(SPACING - 1):
        far = (far @ nbr).astype(bool).tocsr()
    moves_done = cancels = 0
    done_rounds = 0
    for _ in range(rounds):
        kf = form.faces(mover.k)
        sing = np.nonzero((kf != 0) & movable)[0]
        if not len(sing):
            break
        cand: list[tuple[int, int, int]] = []  # (from, to, s); to holding −s is a cancellation
        for f in sing:
            s = int(kf[f])
            for g in nbr.indices[nbr.indptr[f]:nbr.indptr[f + 1]]:
                if g != f and movable[g] and kf[g] in (0, -s):
                    cand.append((int(f), int(g), s))
        if not cand:
            break
        cand = _prune(mover, cand, P)
        if not cand:
            break
        mover._load({f for a, b, _ in cand for f in (a, b)})
        gains = -_deltas(mover, np.array(cand, dtype=np.int64), P)
        order = np.argsort(-gains)
        tol = MIN_GAIN * max(mover.energy, 1e-300)
        if gains[order[0]] <= tol:
            break
        blocked = np.zeros(len(kf), dtype=bool)
        batch = []
        for n in order:
            if gains[n] <= tol:
                break
            a, b, _ = cand[n]
            if blocked[a] or blocked[b]:
                continue
            batch.append(n)
            for f in (a, b):
                blocked[far.indices[far.indptr[f]:far.indptr[f + 1]]] = True
        saved = (mover.k.copy(), mover.sigma.copy(), mover.gz.copy(), mover.energy)
        change: dict[int, int] = {}
        for n in batch:
            a, b, s = cand[n]
            change[a] = 0
            change[b] = 0 if kf[b] == -s else s
        mover.apply(change, _energy(mover, change, kf))
        if mover.energy > saved[3] - tol and len(batch) > 1:
            mover.k, mover.sigma, mover.gz, mover.energy = saved
            a, b, s = cand[order[0]]
            batch = [order[0]]
            change = {a: 0, b: 0 if kf[b] == -s else s}
            mover.apply(change, _energy(mover, change, kf))
        done_rounds += 1
        moves_done += len(batch)
        cancels += sum(1 for n in batch if kf[cand[n][1]] == -cand[n][2])
    return RefineLog(done_rounds, moves_done, cancels, e0, mover.energy)


def _prune(mover, cand: list[tuple[int, int, int]], P: float) -> list[tuple[int, int, int]]:
    """Keep, per source face, the ``KEEP`` moves with the largest linear gain, and only those
    whose linear term is negative. The energy change is ``2sP(λ_b − λ_a) + q`` with
    ``λ = S⁻¹A(σ − ω)`` on the face rows (= W(σ−ω)·z_f, one back-solve for every face) and
    ``q = |Δσ|²_W ≥ 0``, so a move with a non-negative linear term cannot gain: dropping it is
    exact; ranking the rest by the linear term spares the back-solves of the others."""
    form = mover.c
    fac = form.factor
    lam = fac.lu.solve(fac.A @ (mover.sigma - form.omega))
    row = form.sys.integer_rows[form.col_of_face[np.array([b for _, b, _ in cand])]]
    rows_a = form.sys.integer_rows[form.col_of_face[np.array([a for a, _, _ in cand])]]
    s = np.array([c[2] for c in cand], dtype=float)
    lin = 2.0 * s * P * (lam[row] - lam[rows_a])
    best: dict[int, list[tuple[float, int]]] = {}
    for n, (a, _, _) in enumerate(cand):
        if lin[n] < 0:
            best.setdefault(a, []).append((float(lin[n]), n))
    keep = sorted(n for lst in best.values() for _, n in sorted(lst)[:KEEP])
    return [cand[n] for n in keep]


def _deltas(mover, cand: np.ndarray, P: float) -> np.ndarray:
    """Exact energy changes of the moves (from a, to b, index s): a loses s, b gains s (b holds
    0, or −s for a cancellation)."""
    ca, cb = mover.cols(cand[:, 0]), mover.cols(cand[:, 1])
    s = cand[:, 2].astype(float) * P
    za, zb = mover.Z[:, ca], mover.Z[:, cb]
    d = (zb - za) * s  # Δσ per move, one column each
    return 2.0 * s * (mover.gz[cb] - mover.gz[ca]) + np.einsum("ei,ei->i", d,
                                                                mover.c.w[:, None] * d)


def _energy(mover, change: dict[int, int], kf: np.ndarray) -> float:
    """Exact energy after applying ``change`` (face → new index) from the state ``kf``."""
    fs = list(change)
    dv = np.array([change[f] - int(kf[f]) for f in fs], dtype=float)
    d = mover.Z[:, mover.cols(fs)] @ (mover.c.P * dv)
    r = mover.sigma + d - mover.c.omega
    return float(r @ (mover.c.w * r))
