"""The course moves of S2's helix loop, by family: each family builds candidate ``Move``s for
one helix (or one unbalanced cycle), the ``Mover`` scores them exactly and applies the best.

Families (``planner.s2.strategy`` says when each is used):

* ``pair_cancellation``: the helix's two ends are a ±1 pair: remove both.
* ``near_cancellations``: an end with one of its ``CANCEL_NEAR`` nearest opposite indices
  (progress must not hinge on the ends forming a ±1 pair; they are often the ends of two
  different pairs, possibly of one sign).
* ``end_moves``: move an end to the other end's height (within a quarter of half their
  height difference) or across the helix cycle γ, to the ``NEAREST`` free faces.
* ``beside_moves``: move an end to the other end's arc height, ``BESIDE`` periods along the
  row (a vertical ±1 pair winds once whatever its offset; side by side it makes a short row).
* ``repair_moves``: for a cycle left unbalanced, move an index of the excess sign out of its
  region R or one of the other sign into it, from the ``REPAIR_SOURCES`` indices nearest the
  cycle's level, to the 4 nearest free faces.

Actions built on them: ``eliminate_helix`` (the best move of the families, then up to
``REPAIRS`` repairs), ``cancel_cluster`` and ``cancel_nearest`` (a stalled helix's fallbacks).
Every action changes the ``Mover`` in place and returns its log lines.
"""

from __future__ import annotations

import numpy as np

from planner.s2.cycles import HelixCycle
from planner.s2.mover import Move, Mover
from planner.s2.tolerances import HEIGHT_WINDOW

NEAREST = 8  # candidate faces per move kind
REPAIRS = 4  # repair moves per helix for cycles left unbalanced
REPAIR_SOURCES = 8  # indices per side of an unbalanced cycle a repair may move
BESIDE = (1.0, 4.0)  # periods from the other end that a side-by-side move may go
CANCEL_NEAR = 4  # nearest opposite indices a helix end may be cancelled with


def unbalanced(k_faces: np.ndarray, cycles: list[HelixCycle]) -> int:
    """Total |Σ_R k| over the cycles' regions (0: every ∮_γ σ_c = 0 can hold)."""
    return int(sum(abs(int(k_faces[c.region].sum())) for c in cycles))


def nearest(pool: np.ndarray, centroid: np.ndarray, src: int, n: int) -> np.ndarray:
    """The ``n`` faces of ``pool`` nearest face ``src`` (3-D centroid distance)."""
    if not len(pool):
        return pool
    d = np.linalg.norm(centroid[pool] - centroid[src], axis=1)
    return pool[np.argsort(d)[:n]]


def closest_to_level(faces: np.ndarray, hf: np.ndarray, level: float) -> np.ndarray:
    """The ``REPAIR_SOURCES`` faces nearest the cycle's level in h (the cheapest to move
    across it; scoring every index in the region made repairs cost most of an iteration)."""
    return faces[np.argsort(np.abs(hf[faces] - level), kind="stable")[:REPAIR_SOURCES]]


def pair_cancellation(mover: Mover, cyc: HelixCycle) -> list[Move]:
    kf = mover.form.faces(mover.k)
    free = mover.form.free
    a, b = cyc.birth, cyc.death
    if kf[a] and kf[a] == -kf[b] and free[a] and free[b]:
        return [Move(f"cancel the pair at faces {a}, {b}", {a: 0, b: 0})]
    return []


def near_cancellations(mover: Mover, cyc: HelixCycle, centroid: np.ndarray) -> list[Move]:
    kf = mover.form.faces(mover.k)
    free = mover.form.free
    a, b = cyc.birth, cyc.death
    out = []
    for src in (a, b):
        s = int(kf[src])
        if not s or not free[src]:
            continue
        opp = np.nonzero((kf * s < 0) & free)[0]
        for g in nearest(opp, centroid, src, CANCEL_NEAR):
            if int(g) not in (a, b):
                out.append(Move(f"cancel the pair at faces {src}, {int(g)}",
                                {src: int(kf[src]) - int(np.sign(s)),
                                 int(g): int(kf[g]) + int(np.sign(s))}))
    return out


def _movable(mover: Mover, kw_faces: np.ndarray) -> np.ndarray:
    """Free faces holding no course and no wale index (where an index may be moved to)."""
    kf = mover.form.faces(mover.k)
    return mover.form.free & (kf == 0) & (kw_faces == 0)


def end_moves(mover: Mover, cyc: HelixCycle, kw_faces: np.ndarray, hf: np.ndarray,
              centroid: np.ndarray, src: int) -> list[Move]:
    """End ``src`` of the helix to the other end's height, or across γ."""
    kf = mover.form.faces(mover.k)
    s = int(kf[src])
    if not s or not mover.form.free[src]:
        return []
    dst_h = hf[cyc.death] if src == cyc.birth else hf[cyc.birth]
    width = 0.5 * abs(hf[cyc.birth] - hf[cyc.death]) + HEIGHT_WINDOW
    movable = _movable(mover, kw_faces)
    near_h = np.nonzero(movable & (np.abs(hf - dst_h) <= 0.25 * width))[0]
    across = np.nonzero(movable & (cyc.region != cyc.region[src]))[0]
    return [Move(f"move the index {s:+d} from face {src} to face {int(f)}", {src: 0, int(f): s})
            for pool in (near_h, across) for f in nearest(pool, centroid, src, NEAREST)]


def beside_moves(mover: Mover, cyc: HelixCycle, kw_faces: np.ndarray, centroid: np.ndarray,
                 uf: np.ndarray, period: float, src: int) -> list[Move]:
    """End ``src`` to the other end's arc height u, ``BESIDE`` periods along the row."""
    kf = mover.form.faces(mover.k)
    s = int(kf[src])
    if not s or not mover.form.free[src]:
        return []
    dst = cyc.death if src == cyc.birth else cyc.birth
    d = np.linalg.norm(centroid - centroid[dst], axis=1)
    pool = np.nonzero(_movable(mover, kw_faces) & (np.abs(uf - uf[dst]) <= 0.25 * period)
                      & (d >= BESIDE[0] * period) & (d <= BESIDE[1] * period))[0]
    pool = pool[np.argsort(d[pool])]
    picks = pool[np.linspace(0, len(pool) - 1, min(NEAREST, len(pool))).astype(int)]
    return [Move(f"move the index {s:+d} from face {src} beside face {dst} to face {int(f)}",
                 {src: 0, int(f): s}) for f in picks]


def repair_moves(mover: Mover, c: HelixCycle, kw_faces: np.ndarray, hf: np.ndarray,
                 centroid: np.ndarray) -> list[Move]:
    """Moves that bring the unbalanced cycle ``c`` back towards ``Σ_R k = 0``."""
    kf = mover.form.faces(mover.k)
    free = mover.form.free
    s = int(np.sign(kf[c.region].sum()))
    movable = _movable(mover, kw_faces)
    out = []
    # move an index of the excess sign out of R, or one of the other sign into R
    for src in closest_to_level(np.nonzero((kf == s) & c.region & free)[0], hf, c.level):
        for f in nearest(np.nonzero(movable & ~c.region)[0], centroid, int(src), 4):
            out.append(Move(f"repair: move {s:+d} from face {int(src)} out to face {int(f)}",
                            {int(src): 0, int(f): s}))
    for src in closest_to_level(np.nonzero((kf == -s) & ~c.region & free)[0], hf, c.level):
        for f in nearest(np.nonzero(movable & c.region)[0], centroid, int(src), 4):
            out.append(Move(f"repair: move {-s:+d} from face {int(src)} in to face {int(f)}",
                            {int(src): 0, int(f): -s}))
    return out


def eliminate_helix(mover: Mover, kw_faces: np.ndarray, cyc: HelixCycle,
                    cycles: list[HelixCycle], hf: np.ndarray, centroid: np.ndarray,
                    prefer_cancel: bool, force: bool = False,
                    beside: tuple[np.ndarray, float] | None = None) -> list[str]:
    """Best integer move for one helix, then repair moves for unbalanced cycles. ``beside``
    (face arc heights u, period) adds ``beside_moves``."""
    keep = cycles + ([cyc] if cyc.separates else [])
    moves = pair_cancellation(mover, cyc)
    if prefer_cancel or force:
        moves += near_cancellations(mover, cyc, centroid)
    for src in (cyc.birth, cyc.death):
        moves += end_moves(mover, cyc, kw_faces, hf, centroid, src)
        if beside is not None:
            moves += beside_moves(mover, cyc, kw_faces, centroid, beside[0], beside[1], src)
    pick = mover.best(moves, keep, prefer_cancel or force, force)
    if pick is None:
        return [f"helix between faces {cyc.birth} and {cyc.death}: no integer move available"]
    notes = [mover.take(pick)]
    for _ in range(REPAIRS):
        kf = mover.form.faces(mover.k)
        bad = [c for c in keep if int(kf[c.region].sum()) != 0]
        if not bad:
            break
        pick = mover.best(repair_moves(mover, bad[0], kw_faces, hf, centroid), keep)
        if pick is None or pick.unbalanced >= unbalanced(kf, keep):
            notes.append("repair: no move balances the cycles further")
            break
        mover.apply(pick.change, pick.energy)
        notes.append(f"{pick.note} (energy {pick.energy:.6g}, unbalanced cycles "
                     f"{pick.unbalanced})")
    return notes


def cancel_cluster(mover: Mover, ends: tuple[int, int], centroid: np.ndarray,
                   radius: float) -> list[str]:
    """Cancel the ±1 pairs within ``radius`` of a stalled helix's ends (nearest first): the
    helix that keeps coming back moves through such a cluster one pair per iteration."""
    kf = mover.form.faces(mover.k)
    free = mover.form.free
    near = np.zeros(len(kf), dtype=bool)
    for f in ends:
        near |= np.linalg.norm(centroid - centroid[f], axis=1) <= radius
    plus = np.nonzero(near & free & (kf > 0))[0]
    minus = np.nonzero(near & free & (kf < 0))[0]
    if not len(plus) or not len(minus):
        return []
    d = np.linalg.norm(centroid[plus][:, None] - centroid[minus][None, :], axis=2)
    notes = []
    while np.isfinite(d).any():
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        a, b = int(plus[i]), int(minus[j])
        d[i, :] = np.inf
        d[:, j] = np.inf
        move = Move(f"stalled: cancel the pair at faces {a}, {b}",
                    {a: int(kf[a]) - 1, b: int(kf[b]) + 1})
        notes.append(mover.take(mover.best([move], [])))
    return notes


def cancel_nearest(mover: Mover, faces: np.ndarray, centroid: np.ndarray) -> list[str]:
    """Cancel the course index nearest ``faces`` (a helix's wale path) with the opposite
    index nearest to it: the fallback for a stalled helix with no course singular ends."""
    kf = mover.form.faces(mover.k)
    free = mover.form.free
    sing = np.nonzero(free & (kf != 0))[0]
    if not len(sing) or not len(faces):
        return ["helix with no singular ends: no course index left to cancel near it"]
    d = np.linalg.norm(centroid[sing][:, None] - centroid[faces][None, :], axis=2).min(axis=1)
    a = int(sing[np.argmin(d)])
    s = int(np.sign(kf[a]))
    opp = nearest(np.nonzero(free & (kf * s < 0))[0], centroid, a, 1)
    if not len(opp):
        return [f"helix with no singular ends: no index opposite to face {a}"]
    b = int(opp[0])
    move = Move(f"stalled, no singular ends: cancel the pair at faces {a}, {b}",
                {a: int(kf[a]) - s, b: int(kf[b]) + s})
    return [mover.take(mover.best([move], []))]
