"""Proactive level-set bands for S2: helix-elimination cycles imposed before any helix is seen.

A helix needs a course row between the birth and death faces of an offset ±1 pair: the row
born at a must cross every cycle that separates a from b, and each such cycle carries
``∮_γ σ_c = ±P`` (Stokes). So instead of waiting for the trace to find helices, S2 cuts the
mesh by level sets of the course *arc height* u between the rows it expects and asks every
cut to carry no period:

* **Arc height** u (V,): the weighted least-squares potential of the course guidance,
  ``min Σ_e w_e ((d0 u)_e − ω_e)²`` with u = 0 on the start loop (the loop of lowest mean
  time). ``ω_c = ∇h/|∇h|`` makes u ≈ the distance from the start along ∇h, so rows of the
  stripe pattern (``α ≡ P/4 mod P``, α ≡ 0 on the start loop) sit near ``u ≈ P/4 + jP``.
* **Bands**: the levels ``ℓ_j = (j + ¾)·P·width`` (between the expected rows for ``width``
  1) and, for each level, every face-connected component R of ``{f : u_f < ℓ_j}`` (u_f the
  mean of the corners) whose border ``γ = ∂R ∖ ∂M`` is not empty. Each gives a
  ``HelixCycle`` (``cycles.region_cycle``); ``∮_γ σ_c = 0`` is ``Σ_{f∈R} k_f = 0``.
  ``ω_c`` is normal to the isocontours of u, so ``∮_γ ω_c ≈ 0`` and the relaxation pays
  little for these rows. With every band sum 0, the indices pair up inside bands (between
  two neighbouring cuts), so no pair is offset by more than about ``width·P`` in u.
* **Balancing** (``balance_bands``): a small transport problem solved greedily on the
  caller's ``planner.s2.mover.Mover`` (exact energies by cached back-solves). For every
  unbalanced region with excess sign s, candidates move an index s from one of the
  ``SOURCES`` faces of R closest to the cut (in u) to one of the ``TARGETS`` nearest movable
  faces just outside R, or an index −s from just outside into R; the move that leaves the
  fewest unbalanced regions (total ``|Σ_R k|``), then the lowest energy, is applied, until all
  are balanced or no move helps. Only then, as the fallback, the nearest ±1 pair across an
  unbalanced cut is cancelled. Short rows are thereby kept: a pair straddling a cut is moved
  into one band, not removed.

Bands are **no guarantee** and S2 leaves them off by default (``plan_s2(band_width=None)``).
Measured (sock and bunny, Knöppel start): with every band balanced, 11 of 10 and 16 of 14
helices remain. ``∮_γ σ_c = 0`` only says that rows cross a cut as often up as down; the
rows of a real pattern tilt against u, so the row born at one pair's +1 dies at a nearby
pair's −1 one or two bands lower (a helix between *different* pairs), and a pair inside one
band can still wind once (``tests/test_s2_bands.py``: the Fig. 6 pair, moved into one band,
still makes one helix). Where they are used, S2's reactive helix loop stays behind them with
the band cycles kept balanced by its moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import spsolve

from planner.dec import d0
from planner.mesh.record import Mesh
from planner.s2.cycles import HelixCycle, face_adjacency, face_time, region_cycle
from planner.s2.mover import Move, Mover
from planner.s2.moves import nearest, unbalanced

SOURCES = 4  # indices per unbalanced region that may cross its cut (those closest to it)
TARGETS = 4  # receiving faces per crossing index (nearest in 3-D across the cut)
MIN_FACES = 3  # regions smaller than this are islands of u-noise, not bands


@dataclass
class BandLog:
    bands: int  # band cycles imposed
    unbalanced_before: int  # Σ over bands of |Σ_R k| at the start
    unbalanced_after: int
    moves: int  # indices moved across a cut
    cancellations: int  # ±1 pairs cancelled as the fallback
    energy_before: float
    energy_after: float


def arc_height(mesh: Mesh, omega: np.ndarray, weights: np.ndarray, time: np.ndarray
               ) -> np.ndarray:
    """u (V,): least-squares potential of ω, 0 on the start loop (module docstring)."""
    t = np.asarray(time, dtype=float)
    start = min(mesh.loops, key=lambda lp: float(t[lp.vertices].mean()))
    D = d0(mesh)
    L = (D.T @ sp.diags(weights) @ D).tocsr()
    rhs = D.T @ (weights * np.asarray(omega, dtype=float))
    fixed = np.zeros(mesh.n_vertices, dtype=bool)
    fixed[start.vertices] = True
    free = np.nonzero(~fixed)[0]
    u = np.zeros(mesh.n_vertices)
    u[free] = spsolve(L[free][:, free].tocsc(), rhs[free])
    return u


def band_cycles(mesh: Mesh, u: np.ndarray, period: float, width: float = 1.0
                ) -> list[HelixCycle]:
    """The band cycles of the arc height u (module docstring), lowest level first."""
    uf = face_time(mesh, u)
    adj = face_adjacency(mesh)
    step = width * period
    out: list[HelixCycle] = []
    level = 0.75 * step
    top = float(uf.max())
    while level < top:
        keep = np.nonzero(uf < level)[0]
        if len(keep):
            _, lab = connected_components(adj[keep][:, keep], directed=False)
            for c in range(int(lab.max()) + 1):
                faces = keep[lab == c]
                if len(faces) < MIN_FACES:
                    continue
                region = np.zeros(mesh.n_faces, dtype=bool)
                region[faces] = True
                cyc = region_cycle(mesh, region, level)
                if len(cyc.edges):
                    out.append(cyc)
        level += step
    return out


def balance_bands(mover: Mover, bands: list[HelixCycle], movable_extra: np.ndarray,
                  centroid: np.ndarray, uf: np.ndarray, max_steps: int = 400) -> BandLog:
    """Move indices across band cuts until every band sum is 0 (module docstring). ``mover``
    is changed in place; ``movable_extra`` (F,) bool marks the faces
    that may receive an index (e.g. not singular in the wale form)."""
    form = mover.form
    free = form.free
    kf = form.faces(mover.k)
    before, e0 = unbalanced(kf, bands), mover.energy
    moves = cancels = 0
    for _ in range(max_steps):
        kf = form.faces(mover.k)
        total = unbalanced(kf, bands)
        if total == 0:
            break
        cand = _crossings(kf, bands, free, free & movable_extra & (kf == 0), centroid, uf)
        pick = mover.best(cand, bands) if cand else None
        if pick is None or pick.unbalanced >= total:
            cand = _cancellations(kf, bands, free, centroid)
            pick = mover.best(cand, bands) if cand else None
            if pick is None or pick.unbalanced >= total:
                break
            cancels += 1
        else:
            moves += 1
        mover.apply(pick.change, pick.energy)
    return BandLog(len(bands), before, unbalanced(form.faces(mover.k), bands), moves, cancels,
                   e0, mover.energy)


def _crossings(kf: np.ndarray, bands: list[HelixCycle], free: np.ndarray, empty: np.ndarray,
               centroid: np.ndarray, uf: np.ndarray) -> list[Move]:
    """Moves of one index across the cut of an unbalanced band, from its side of excess out or
    from the other side in, by the faces closest to the cut."""
    moves: list[Move] = []
    seen: set[tuple[int, int]] = set()
    for c in bands:
        s = int(np.sign(kf[c.region].sum()))
        if not s:
            continue
        for sign, inside, word in ((s, True, "out of"), (-s, False, "into")):
            side = c.region if inside else ~c.region
            src = np.nonzero((kf * sign > 0) & side & free)[0]
            src = src[np.argsort(np.abs(uf[src] - c.level))[:SOURCES]]
            dest = np.nonzero(empty & ~side)[0]
            for a in src:
                for b in nearest(dest, centroid, int(a), TARGETS):
                    if (int(a), int(b)) in seen:
                        continue
                    seen.add((int(a), int(b)))
                    moves.append(Move(f"band {c.level:.4g}: move {sign:+d} from face {int(a)} "
                                      f"{word} the band to face {int(b)}",
                                      {int(a): int(kf[a]) - sign, int(b): sign}))
    return moves


def _cancellations(kf: np.ndarray, bands: list[HelixCycle], free: np.ndarray,
                   centroid: np.ndarray) -> list[Move]:
    """Fallback: cancel, per unbalanced band, the nearest pair of an excess index inside and an
    opposite one outside."""
    moves: list[Move] = []
    for c in bands:
        s = int(np.sign(kf[c.region].sum()))
        if not s:
            continue
        ins = np.nonzero((kf * s > 0) & c.region & free)[0]
        outs = np.nonzero((kf * s < 0) & ~c.region & free)[0]
        if not len(ins) or not len(outs):
            continue
        d = np.linalg.norm(centroid[ins][:, None] - centroid[outs][None, :], axis=2)
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        a, b = int(ins[i]), int(outs[j])
        moves.append(Move(f"band {c.level:.4g}: cancel the pair at faces {a}, {b}",
                          {a: int(kf[a]) - s, b: int(kf[b]) + s}))
    return moves
