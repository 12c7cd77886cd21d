"""Lay one cycle of loops (a tube course) on the two beds, close to where its loops are now.

Convention: a cycle ``s_0 … s_{m-1}`` in yarn order is laid as a *front run* of ``a`` slots at
front logical needles ``L … L+a-1`` (left to right) followed by a *back run* of ``b = m - a``
slots at back logical needles ``M+b-1 … M`` (right to left), so knitting the cycle in order is
front ``+`` then back ``-``; logical needles map to knitout needles as in
``planner.schedule.needles``. The runs are balanced (|a - b| <= 1) and their ends line up within
``EDGE_SLACK`` needles, so the yarn turning round each side of the tube crosses a short gap.

Each slot comes with the homes (bed, logical) of the loops that will be on it (none for a cast
on). The layout keeps as many loops in place as it can: the run split maximises the loops
already on their run's bed, and the offsets L and M are the values most loops already agree on
(each loop that agrees costs no transfer), among those that keep the edges aligned, stay on the
bed and keep ``TUBE_GAP`` empty needles from the ``blocked`` homes of other tubes (so two tubes
side by side, after a split, are not knit together). Ties go to the value nearest the
``anchor``; a cycle whose loops agree on no place that fits goes to the free room nearest the
loops' mean position (the anchor's, for a cast-on), so the loops that must move move least.
"""

from __future__ import annotations

from bisect import bisect_left
from collections import Counter
from dataclasses import dataclass

import numpy as np

from planner.schedule.errors import ScheduleError
from planner.schedule.needles import Home

EDGE_SLACK = 3  # needles by which the front and back ends of a tube may differ
TUBE_GAP = 1  # empty logical needles kept between a tube and the others on the same bed


@dataclass
class CycleLayout:
    homes: list[Home]  # target home of each slot, in slot order
    start: int  # slot index of the leftmost front slot
    front: int  # a, number of front slots


def _split(m: int, want_front: np.ndarray, want_back: np.ndarray) -> tuple[int, int]:
    """(start, a): front run = slots start … start+a-1 (cyclic); most slots on a bed they want."""
    if m == 1:
        return 0, 1
    sizes = sorted({m // 2, (m + 1) // 2}, reverse=True)
    f2 = np.concatenate([[0], np.cumsum(np.concatenate([want_front, want_front]))])
    b2 = np.concatenate([[0], np.cumsum(np.concatenate([want_back, want_back]))])
    total_back = int(want_back.sum())
    best = (-1, 0, 0)
    s = np.arange(m)
    for a in sizes:
        score = (f2[s + a] - f2[s]) + total_back - (b2[s + a] - b2[s])
        i = int(np.argmax(score))
        if score[i] > best[0]:
            best = (int(score[i]), i, a)
    return best[1], best[2]


def layout_cycle(desired: list[list[Home]], *, anchor: int, needles: int,
                 blocked: set[Home], where: str) -> CycleLayout:
    """Targets for a cycle; ``anchor`` is the logical centre used when no loop is placed yet."""
    m = len(desired)
    want_f = np.array([any(bed == "f" for bed, _ in d) for d in desired], dtype=np.int64)
    want_b = np.array([any(bed == "b" for bed, _ in d) for d in desired], dtype=np.int64)
    start, a = _split(m, want_f, want_b)
    b = m - a
    front = [(start + j) % m for j in range(a)]
    back = [(start + a + j) % m for j in range(b)]
    hits_l: Counter[int] = Counter()
    hits_m: Counter[int] = Counter()
    for j, s in enumerate(front):
        for bed, p in desired[s]:
            if bed == "f":
                hits_l[p - j] += 1
    for j, s in enumerate(back):
        for bed, q in desired[s]:
            if bed == "b":
                hits_m[q - (b - 1 - j)] += 1

    max_p = needles // 2  # f(2p) <= needles
    max_q = (needles - 1) // 2  # b(2q+1) <= needles

    taken = {bed: sorted(x for bd, x in blocked if bd == bed) for bed in "fb"}

    def free(bed: str, lo: int, hi: int) -> bool:
        """No blocked home on ``bed`` within lo … hi."""
        xs = taken[bed]
        i = bisect_left(xs, lo)
        return i == len(xs) or xs[i] > hi

    def fits(lo: int, mo: int) -> bool:
        if lo < 1 or lo + a - 1 > max_p:
            return False
        if b and (mo < 0 or mo + b - 1 > max_q):
            return False
        g = TUBE_GAP
        return free("f", lo - g, lo + a - 1 + g) and (not b or free("b", mo - g, mo + b - 1 + g))

    def m_window(lo: int) -> list[int]:
        if not b:
            return [lo]
        out = []
        for mo in range(lo - 3, lo + 3):
            left = (2 * mo + 1) - 2 * lo
            right = (2 * (mo + b - 1) + 1) - 2 * (lo + a - 1)
            if abs(left) <= EDGE_SLACK and abs(right) <= EDGE_SLACK:
                out.append(mo)
        return out

    centre_l = anchor - a // 2
    cands_l = sorted(set(hits_l) | {mo + d for mo in hits_m for d in (-1, 0, 1)} | {centre_l})
    best: tuple | None = None
    for lo in cands_l:
        for mo in m_window(lo):
            if not fits(lo, mo):
                continue
            score = hits_l[lo] + (hits_m[mo] if b else 0)
            gaps = abs((2 * mo + 1) - 2 * lo) + abs(2 * (mo + b - 1) + 1 - 2 * (lo + a - 1))
            key = (score, -gaps, -abs(lo - centre_l))
            if best is None or key > best[0]:
                best = (key, lo, mo)
    placed = [p for d in desired for _, p in d]
    if best is None or (placed and best[0][0] == 0):
        # no place the loops agree on fits: the free room nearest the loops' mean position
        # (the anchor's, for a cast-on), so the loops that must move move least
        centre_l = round(sum(placed) / len(placed)) - a // 2 if placed else centre_l
        best = None
        for dist in range(max_p + 1):
            for lo in (centre_l - dist, centre_l + dist):
                for mo in m_window(lo):
                    if fits(lo, mo):
                        best = ((0,), lo, mo)
                        break
                if best:
                    break
            if best:
                break
    if best is None:
        raise ScheduleError(f"{where}: a tube of {m} loops ({a} front, {b} back, half gauge) "
                            f"does not fit on the bed of {needles} needles beside the other "
                            "tubes; use a machine with more needles or a smaller model")
    _, lo, mo = best
    homes: list[Home] = [("f", 0)] * m
    for j, s in enumerate(front):
        homes[s] = ("f", lo + j)
    for j, s in enumerate(back):
        homes[s] = ("b", mo + (b - 1 - j))
    return CycleLayout(homes, start, a)


def is_laid_out(homes: list[Home]) -> bool:
    """Whether slots at these homes already form a layout of this module's convention: one
    front run rising by one needle and one back run falling by one, in slot order, balanced,
    ends within ``EDGE_SLACK``. (A cycle that passes needs no transfer.)"""
    m = len(homes)
    front = [i for i in range(m) if homes[i][0] == "f"]
    a = len(front)
    b = m - a
    if abs(a - b) > 1 or a == 0:
        return False
    start = next((i for i in front if homes[i - 1][0] != "f"), front[0]) if b else front[0]
    if b == 0:
        start = min(front, key=lambda i: homes[i][1])
    order = [homes[(start + j) % m] for j in range(m)]
    fr, bk = order[:a], order[a:]
    if any(bed != "f" for bed, _ in fr) or any(bed != "b" for bed, _ in bk):
        return False
    if any(fr[j + 1][1] != fr[j][1] + 1 for j in range(a - 1)):
        return False
    if any(bk[j + 1][1] != bk[j][1] - 1 for j in range(b - 1)):
        return False
    if b:
        left = (2 * bk[-1][1] + 1) - 2 * fr[0][1]
        right = (2 * bk[0][1] + 1) - 2 * fr[-1][1]
        if abs(left) > EDGE_SLACK or abs(right) > EDGE_SLACK:
            return False
    return True
