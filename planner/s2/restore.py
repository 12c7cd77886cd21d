"""Re-inserting cancelled ±1 pairs once S2's helix loop is helix-free (short rows back).

The helix loop's guaranteed-progress move is the cancellation of a ±1 course pair: it removes
a short row, and the repairs that keep the helix cycles balanced cancel more. Many of those
pairs were not what made the helix (a helix's birth and death faces are often the ends of two
different pairs, and a cycle along an isocontour of h cuts every pair straddling its level),
so once the pattern is helix-free S2 tries them again:

1. **Candidates**: every pair the loop cancelled (``removed``, as ``{face: old index}``) whose
   faces are all still 0 and may hold an index (``movable``), as it was or with one end
   moved to one of the ``near`` faces closest to it that lie in the other end's *cell* (the
   same side of every balanced helix cycle): a pair inside one cell keeps every cycle
   balanced, so the helix that cycle stands for cannot come back; the variant of lowest
   energy that keeps the cycles balanced is the pair's candidate (all variants are scored in
   one call, energies only for those that keep the cycles balanced).
2. **Energy first**: each candidate's exact energy change on the current state is scored on
   the caller's ``planner.s2.mover.Mover``; in order of gain, a candidate is re-inserted when
   its exact change *given the ones already re-inserted* lowers the energy (interactions are
   exact: the mover keeps σ current) and it lies ``spacing`` or more from the pairs already
   re-inserted in this round (far-apart pairs rarely reroute each other's rows, so a helix
   can be blamed on the pair nearest its ends).
3. **Verified by a trace** (``verify``: k → the birth and death faces of every helix, empty
   when helix-free). If helices appear, the re-inserted pairs with a face among their ends
   and, for every end, the re-inserted pair nearest to it (so each helix costs at least one
   pair) are excluded and step 2 is redone; from half the ``rounds`` on, only on the pairs
   the round kept (so the set shrinks: a newcomer cannot bring a helix in place of the one
   removed)
   from the helix-free state, for at most ``rounds`` traces. If no round is helix-free the
   mover is put back to the helix-free state it started from.

The result is never helical (the last accepted state passed the trace) and never higher in
energy than the helix-free state it starts from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.s2.mover import Move, Mover
from planner.s2.tolerances import ACCEPT


@dataclass
class RestoreLog:
    candidates: int  # cancelled pairs that could come back
    restored: int  # pairs re-inserted in the accepted state
    rounds: int  # traces spent verifying
    energy_before: float
    energy_after: float


def restore_pairs(mover: Mover, removed: list[dict[int, int]], movable: np.ndarray,
                  verify: Callable[[np.ndarray], set[int]], rounds: int = 3,
                  cycles: list | None = None, centroid: np.ndarray | None = None,
                  near: int = 8, spacing: float = 0.0) -> RestoreLog:
    """Re-insert cancelled pairs that lower the energy without making a helix (module
    docstring). ``mover`` (at a helix-free state) is changed in place."""
    form = mover.form
    saved = mover.snapshot()
    e0 = mover.energy
    kf = form.faces(mover.k)
    free = (form.col_of_face >= 0) & movable
    cands, seen = [], set()
    for ch in removed:
        fs = [int(f) for f in ch]
        if any(kf[f] != 0 or not free[f] or f in seen for f in fs):
            continue
        seen.update(fs)
        cands.append({f: int(ch[f]) for f in fs})
    log = RestoreLog(len(cands), 0, 0, e0, e0)
    if not cands:
        return log
    cycles = cycles or []
    # the cell of a face: which cycle regions hold it; a pair inside one cell keeps every
    # cycle balanced, so each pair is also tried with one end moved into the other's cell
    cell = (np.array([c.region for c in cycles]).T if cycles
            else np.zeros((len(kf), 0), dtype=bool))
    variants: list[list[dict[int, int]]] = []
    for ch in cands:
        opts = [ch]
        if centroid is not None and len(ch) == 2:
            (a, sa), (b, sb) = ch.items()
            for keep, ks, other in ((a, sa, b), (b, sb, a)):
                pool = np.nonzero(free & (kf == 0) & (cell == cell[keep]).all(axis=1))[0]
                pool = pool[pool != keep]
                d = np.linalg.norm(centroid[pool] - centroid[other], axis=1)
                opts += [{keep: ks, int(g): ch[other]} for g in pool[np.argsort(d)[:near]]]
        variants.append(opts)
    # every variant that keeps the cycles balanced scored on the one state in one call
    # (``Mover.energies`` scores each move on its own: the same bits as one call per variant)
    flat = [Move("restore", ch) for opts in variants for ch in opts]
    left = mover.unbalanced(flat, cycles)
    scored = np.full(len(flat), np.inf)
    if (left == 0).any():
        scored[left == 0] = mover.energies([m for m, u in zip(flat, left, strict=True) if u == 0])
    gains, best = [], []
    pos = 0
    for opts in variants:
        e_opts, ok = scored[pos:pos + len(opts)], left[pos:pos + len(opts)] == 0
        pos += len(opts)
        # the lowest energy among the variants that keep the cycles balanced (the first of
        # equal ones)
        n = int(np.flatnonzero(ok)[np.argmin(e_opts[ok])]) if ok.any() else 0
        gains.append(e0 - (float(e_opts[n]) if ok.any() else np.inf))
        best.append(opts[n])
    cands = best
    order = [n for n in np.argsort(gains)[::-1] if gains[n] > ACCEPT * e0]
    excluded: set[int] = set()
    for _ in range(rounds):
        mover.restore(saved)
        accepted = []
        taken = np.zeros((0, 3))
        for n in order:
            if n in excluded:
                continue
            at = centroid[list(cands[n])] if centroid is not None else np.zeros((0, 3))
            if spacing > 0 and len(taken) and len(at) and np.min(
                    np.linalg.norm(taken[:, None] - at[None, :], axis=2)) < spacing:
                continue  # too close to a pair re-inserted in this round: the next one
            move = [Move("restore", cands[n])]
            if mover.unbalanced(move, cycles)[0]:
                continue  # unbalances a cycle: its energy does not matter
            energy = float(mover.energies(move)[0])
            if energy < mover.energy - ACCEPT * e0:
                mover.apply(cands[n], energy)
                accepted.append(n)
                taken = np.vstack([taken, at])
        if not accepted:
            break
        log.rounds += 1
        blamed = verify(mover.k)
        if not blamed:
            log.restored, log.energy_after = len(accepted), mover.energy
            return log
        bad = {n for n in accepted if blamed & set(cands[n])}
        if centroid is not None:  # and, for every helix end, the re-inserted pair nearest it
            ends = np.array(sorted(blamed))
            for f in ends:
                dist = [min(np.linalg.norm(centroid[g] - centroid[f]) for g in cands[n])
                        for n in accepted]
                bad.add(accepted[int(np.argmin(dist))])
        if not bad:  # no position to go by: drop the weaker half and try again
            bad = set(sorted(accepted, key=lambda n: gains[n])[:max(1, len(accepted) // 2)])
        excluded.update(bad)
        if log.rounds >= rounds // 2:
            # from half the budget on, the next round tries only what this one kept: the set
            # shrinks, so a newcomer cannot bring a helix in place of the one just removed
            order = [n for n in accepted if n not in bad]
    mover.restore(saved)
    return log
