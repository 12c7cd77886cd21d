"""Refinement of stripe indices: greedy moves over a few face rings, each scored exactly.

Energy (one form, its integers k fixed): ``E(k) = min_σ Σ_e w_e (σ_e − ω_e)²`` s.t.
``Aσ + Ck = b``. With ``S = A W⁻¹ Aᵀ`` (the mover's factorisation), ``G = S⁻¹`` and the potential
``λ = G A(σ − ω)`` on the rows, a change Δr of the right side changes the energy by exactly
``ΔE = 2 λ·Δr + Δr·G Δr`` and the potential by ``G Δr``. Face index k_f enters its face row's
right side as ``P k_f``, so moving index s from face a to face b (``Δr = sP(e_b − e_a)``) costs
(``energy_change``)

    ΔE(a→b) = 2sP(λ_b − λ_a) + s²P²(G_aa + G_bb − 2 G_ab)

— a cancellation when b holds −s, same formula; an index of size ≥ 2 may also shed one unit
this way (s = ±1: two decreases in one face are two wales ending at one point). Adding index t
at face b alone (``Δr = tP e_b``; ``creations``) costs ``2tPλ_b + P² G_bb`` and removing s from
a costs ``−2sPλ_a + s²P² G_aa``: these change the total index, i.e. the wale count of a
boundary loop that no row ties (on the wale form the last loop,
``planner.constraints.WaleClosure``); where every loop is tied, Δr is inconsistent, G is of
order 1/ε there (``planner.solve.factor``) and the score rejects it. One back-solve gives λ on
every face, one per face its column G_{·f} (the form's ``GreenCache``; S never changes). Scores
are exact up to that regularisation ε (relative ~10⁻⁹ for moves, ~10⁻⁶ for a net index change).

Rounds. The sources are the singular movable faces; the targets of a source are the movable
faces within ``reach`` rings (``nbr`` powers) holding 0 or −s. A move whose linear term is ≥ 0
cannot gain (the quadratic term is ≥ 0) and is dropped; the rest are ranked by the estimate with
``G_bb ≈ G_aa`` and the ``keep`` best of each source get exact scores. All candidate moves of
the round are then taken greedily in order of exact gain, each re-scored exactly against the
current state (λ updated after every accepted move) and accepted only if it still gains more
than ``MIN_GAIN`` of the energy: the energy falls with every accepted move and no batch can
overshoot. Rounds repeat until one accepts nothing or ``rounds`` is reached. An index walks up
to ``reach`` rings per round towards lower energy, never onto or off faces the caller marks
immovable (user placements, faces singular in the other form).

Why: the Knöppel indices sit near a minimum of E but not at it (clusters of decreases at one
height whose wales converge, ±1 dipoles); the potential makes long moves as cheap to score as
short ones, and the sequential exact acceptance replaces the spacing rule a batch of
independently scored moves would need. The mover's σ and energy are re-solved (with iterative
refinement) once at the end (``Mover.set_state``: its potential follows the new σ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from planner.mesh.record import Mesh
from planner.s2.green import GreenCache
from planner.s2.mover import Mover
from planner.s2.tolerances import MIN_GAIN, TINY

KEEP = 4  # exactly scored targets per source face
REACH = 3  # face rings a source may move per round
CREATE = 8  # exactly scored creation sites per sign and round


@dataclass
class RefineLog:
    rounds: int
    moves: int
    cancellations: int
    energy_before: float
    energy_after: float
    creations: int = 0
    deletions: int = 0
    solves: int = 0  # back-solves spent (one per face column, plus one per round for λ)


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


def refine_indices(mover: Mover, movable: np.ndarray, nbr: sp.csr_matrix, rounds: int = 8, *,
                   reach: int = REACH, keep: int = KEEP, creations: bool = True) -> RefineLog:
    """Walk the mover's face indices downhill (module docstring); ``movable`` (F,) says which
    faces may receive or lose an index, ``reach`` how many rings of ``nbr`` (edge-adjacent
    faces, diagonal included) a move spans, ``creations`` whether single indices may be added
    or removed. Changes ``mover`` in place; its energy never rises."""
    form = mover.form
    P = form.P
    movable = np.asarray(movable, dtype=bool) & (form.col_of_face >= 0)
    ring = nbr.tocsr().astype(bool)
    for _ in range(max(reach, 1) - 1):
        ring = (ring @ nbr).astype(bool).tocsr()
    e0 = energy = mover.energy
    if not movable.any() or rounds <= 0:
        return RefineLog(0, 0, 0, e0, e0)
    green = form.green
    solves0 = green.solves
    k = mover.k.copy()
    lam = green.potential(mover.sigma, form.omega)
    solves = 1
    log = RefineLog(0, 0, 0, e0, e0)
    for _ in range(rounds):
        kf = form.faces(k)
        sing = np.nonzero((kf != 0) & movable)[0]
        cand = _candidates(green, lam, kf, sing, movable, ring, P, keep, creations)
        if creations:
            cand += _creation_sites(green, lam, kf, movable, P)
        if not cand:
            break
        cand.sort(key=lambda m: m[0])
        tol = MIN_GAIN * max(energy, TINY)
        accepted = 0
        for _, a, b, s in cand:
            # re-check against the current state: earlier moves this round may have taken a
            # face or shifted the potential. s is the amount moved: a must still hold at least
            # s (same sign), b must hold 0 or −s (or 0 only, for a creation)
            if a >= 0 and (int(kf[a]) * s <= 0 or abs(int(kf[a])) < abs(s)):
                continue
            if b >= 0 and int(kf[b]) not in ((0,) if a < 0 else (0, -s)):
                continue
            d = energy_change(green, lam, a, b, s, P)
            if d >= -tol:
                continue
            if a >= 0:
                lam -= s * P * green.column(a)
                kf[a] -= s
            if b >= 0:
                lam += s * P * green.column(b)
                log.cancellations += int(kf[b] == -s and a >= 0)
                kf[b] += s
            log.creations += int(a < 0)
            log.deletions += int(b < 0)
            log.moves += int(a >= 0 and b >= 0)
            energy += d
            accepted += 1
        has = form.col_of_face >= 0
        k[form.col_of_face[has]] = kf[has]
        log.rounds += 1
        green.forget({int(f) for f in np.nonzero(kf)[0]})
        if not accepted:
            break
    if not np.array_equal(k, mover.k):
        sigma, e, _ = form.solve(k)
        if e < e0:  # the exact re-solve confirms the descent (always, barring round-off)
            mover.set_state(k, sigma, e)
        else:  # nothing kept: say so
            log = RefineLog(log.rounds, 0, 0, e0, e0)
    log.energy_after = mover.energy
    log.solves = solves + green.solves - solves0
    return log


def _candidates(green: GreenCache, lam: np.ndarray, kf: np.ndarray, sing: np.ndarray,
                movable: np.ndarray, ring: sp.csr_matrix, P: float, keep: int,
                removals: bool) -> list[tuple[float, int, int, int]]:
    """(exact ΔE, from a, to b or −1, amount s moved) for the ``keep`` best targets of each
    source (by the estimate ``G_bb ≈ G_aa``), for its whole index and, if that is ±2 or more,
    for one unit of it; with ``removals``, the removal of each source's index."""
    row = green.row_of_face
    out = []
    for a in sing:
        a = int(a)
        whole = int(kf[a])
        ga = green.column(a)
        gaa = green.diag(a)
        if removals:
            out.append((-2 * whole * P * lam[row[a]] + (whole * P) ** 2 * gaa, a, -1, whole))
        tg_all = ring.indices[ring.indptr[a]:ring.indptr[a + 1]]
        # the whole index moves; an index of size > 1 may also split off one unit
        for s in ((whole,) if abs(whole) == 1 else (whole, int(np.sign(whole)))):
            q = (s * P) ** 2
            tg = tg_all[(tg_all != a) & movable[tg_all] & ((kf[tg_all] == 0) |
                                                            (kf[tg_all] == -s))]
            if not len(tg):
                continue
            lin = 2 * s * P * (lam[row[tg]] - lam[row[a]])
            ok = lin < 0  # a non-negative linear term cannot gain: exact pruning
            tg, lin = tg[ok], lin[ok]
            est = lin + q * (2 * gaa - 2 * ga[row[tg]])
            for n in np.argsort(est)[:keep]:
                b = int(tg[n])
                d = lin[n] + q * (gaa + green.diag(b) - 2 * ga[row[b]])
                out.append((float(d), a, b, s))
    return out


def _creation_sites(green: GreenCache, lam: np.ndarray, kf: np.ndarray, movable: np.ndarray,
                    P: float) -> list[tuple[float, int, int, int]]:
    """(exact ΔE, −1, b, t): adding index t = ±1 at the ``CREATE`` free faces with the most
    negative linear term ``2tPλ_b`` per sign."""
    free = np.nonzero(movable & (kf == 0))[0]
    out = []
    for t in (1, -1):
        lin = 2 * t * P * lam[green.row_of_face[free]]
        for n in np.argsort(lin)[:CREATE]:
            if lin[n] >= 0:
                break
            b = int(free[n])
            out.append((float(lin[n] + P * P * green.diag(b)), -1, b, t))
    return out


def energy_change(green: GreenCache, lam: np.ndarray, a: int, b: int, s: int, P: float
                  ) -> float:
    """Exact ΔE of taking s from face a (a ≥ 0; −1: none) and adding s at face b (b ≥ 0;
    −1: none) in the state of potential ``lam`` (module docstring)."""
    row = green.row_of_face
    q = (s * P) ** 2
    d = 0.0
    if a >= 0:
        d += -2 * s * P * lam[row[a]] + q * green.diag(a)
    if b >= 0:
        d += 2 * s * P * lam[row[b]] + q * green.diag(b)
    if a >= 0 and b >= 0:
        d -= 2 * q * green.column(a)[row[b]]
    return d


def spread_indices(mover: Mover, movable: np.ndarray, nbr: sp.csr_matrix, *, reach: int = REACH,
                   max_rings: int = 12) -> int:
    """Split every movable face index of size ≥ 2 into single units on distinct faces.

    A face holding k ≥ 2 wale decreases is ``|k|`` wales ending at one point; where the
    period is small against the faces (a few stripes per triangle) the singular interpolant of
    such a face bends wales back across the rows around it, and the tracer's decrease links
    then run downwards: a helix with no course singular ends, which no course move removes
    (measured on the sock at P = ¼ of the median edge: −4 and −3 faces in the toe, two such
    helices left). Each step moves one unit ``sign(k_a)`` from the face a of largest ``|k|``
    to the free face (index 0, ``movable``) of lowest exact energy change (the module's ΔE,
    which may be positive: the split is required, not optional) among the free faces within
    ``reach`` rings of the nearest ring that has one (up to ``max_rings``: where every face
    near a tip already holds a unit, the decreases spread further down), until every index is
    ±1 or no free face is in reach. Any face of the form may shed units (even one the caller
    keeps from receiving any, e.g. a face singular in the other form); only ``movable``
    faces receive them. ``refine_indices`` never merges units again (its
    targets hold 0 or the opposite sign). Changes ``mover`` in place (σ and energy re-solved
    once at the end); returns the number of units moved."""
    form = mover.form
    P = form.P
    movable = np.asarray(movable, dtype=bool) & (form.col_of_face >= 0)
    source = form.col_of_face >= 0
    kf = form.faces(mover.k)
    if not (source & (np.abs(kf) >= 2)).any():
        return 0
    adj = nbr.tocsr().astype(bool)
    green = form.green
    lam = green.potential(mover.sigma, form.omega)
    moved = 0
    while True:
        big = np.nonzero(source & (np.abs(kf) >= 2))[0]
        if not len(big):
            break
        a = int(big[np.argmax(np.abs(kf[big]))])
        s = int(np.sign(kf[a]))
        tg = _free_near(adj, a, movable & (kf == 0), reach, max_rings)
        if not len(tg):
            source[a] = False  # nowhere to go: leave it (the caller sees it in k)
            continue
        d = [energy_change(green, lam, a, int(b), s, P) for b in tg]
        b = int(tg[int(np.argmin(d))])
        lam += s * P * (green.column(b) - green.column(a))
        kf[a] -= s
        kf[b] += s
        moved += 1
        green.forget({int(f) for f in np.nonzero(source & (np.abs(kf) >= 2))[0]})
    _settle(mover, form, kf)
    return moved


def _free_near(adj: sp.csr_matrix, a: int, free: np.ndarray, reach: int, max_rings: int
               ) -> np.ndarray:
    """The ``free`` faces within ``reach`` rings of the first ring round face a that holds
    one (breadth-first over ``adj``), empty if none lies within ``max_rings`` rings."""
    seen = np.zeros(adj.shape[0], dtype=bool)
    seen[a] = True
    frontier = np.array([a])
    found: list[np.ndarray] = []
    first = -1
    for ring in range(1, max_rings + 1):
        nxt = np.unique(adj[frontier].indices)
        nxt = nxt[~seen[nxt]]
        if not len(nxt):
            break
        seen[nxt] = True
        frontier = nxt
        hit = nxt[free[nxt]]
        if len(hit) and first < 0:
            first = ring
        if first >= 0:
            found.append(hit)
            if ring - first + 1 >= reach:
                break
    return np.concatenate(found) if found else np.zeros(0, dtype=np.int64)


def lower_units(mover: Mover, sources: np.ndarray, movable: np.ndarray, nbr: sp.csr_matrix,
                height: np.ndarray, *, reach: int = REACH, max_rings: int = 12) -> int:
    """Move the index of every singular face in ``sources`` to a free ``movable`` face of
    lower ``height`` (face time), the one of lowest exact ΔE among the free lower faces within
    ``reach`` rings of the first ring that has one (up to ``max_rings``).

    The fallback for a helix with no course singular ends that outlives the split
    (``spread_indices``) where no course index is near: a wale decrease that sits above the
    last row round a tip (a pole fan of coarse triangles at a small period) finds no node to
    decrease into, and the tracer's fix-up then links it to a lower row; one face ring down,
    the decrease falls between two rows again. Each unit moves whole (``sources`` hold ±1
    after the split). Changes ``mover`` in place (σ and energy re-solved once); returns the
    number of units moved."""
    form = mover.form
    P = form.P
    free = np.asarray(movable, dtype=bool) & (form.col_of_face >= 0)
    kf = form.faces(mover.k)
    todo = [int(a) for a in sources if kf[a] != 0 and form.col_of_face[a] >= 0]
    if not todo:
        return 0
    adj = nbr.tocsr().astype(bool)
    green = form.green
    lam = green.potential(mover.sigma, form.omega)
    moved = 0
    for a in sorted(todo, key=lambda f: -height[f]):  # the highest first
        s = int(kf[a])
        tg = _free_near(adj, a, free & (kf == 0) & (height < height[a]), reach, max_rings)
        if not len(tg):
            continue
        d = [energy_change(green, lam, a, int(b), s, P) for b in tg]
        b = int(tg[int(np.argmin(d))])
        lam += s * P * (green.column(b) - green.column(a))
        kf[a], kf[b] = 0, s
        moved += 1
    if not moved:
        return 0
    _settle(mover, form, kf)
    return moved


def _settle(mover: Mover, form, kf: np.ndarray) -> None:
    """Give the mover the face indices ``kf`` (F,), re-solved exactly."""
    k = form.with_faces(mover.k, kf)
    sigma, e, _ = form.solve(k)
    mover.set_state(k, sigma, e)
