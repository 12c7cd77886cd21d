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
With ``weigh_splits`` the run split is chosen among all those that put equally many loops on
their bed for the offsets most loops agree on (a tube left unbalanced by a branch keeps its
loops in place); without, the first such split is taken.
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


def _splits(m: int, want_front: np.ndarray, want_back: np.ndarray) -> list[tuple[int, int]]:
    """Every (start, a) with the most slots on a bed they want (front run = slots start …
    start+a-1, cyclic), the larger front run first, then the lowest start."""
    if m == 1:
        return [(0, 1)]
    sizes = sorted({m // 2, (m + 1) // 2}, reverse=True)
    f2 = np.concatenate([[0], np.cumsum(np.concatenate([want_front, want_front]))])
    b2 = np.concatenate([[0], np.cumsum(np.concatenate([want_back, want_back]))])
    total_back = int(want_back.sum())
    s = np.arange(m)
    scores = [(f2[s + a] - f2[s]) + total_back - (b2[s + a] - b2[s]) for a in sizes]
    top = max(int(sc.max()) for sc in scores)
    return [(int(i), a) for a, sc in zip(sizes, scores, strict=True)
            for i in np.flatnonzero(sc == top)]


def layout_cycle(desired: list[list[Home]], *, anchor: int, needles: int,
                 blocked: set[Home], where: str, weigh_splits: bool = False) -> CycleLayout:
    """Targets for a cycle; ``anchor`` is the logical centre used when no loop is placed yet.
    ``weigh_splits``: of the run splits that put equally many loops on their bed, take the one
    whose offsets keep most loops on their needles (else the first split)."""
    m = len(desired)
    want_f = np.array([any(bed == "f" for bed, _ in d) for d in desired], dtype=np.int64)
    want_b = np.array([any(bed == "b" for bed, _ in d) for d in desired], dtype=np.int64)
    splits = _splits(m, want_f, want_b)
    placed = [p for d in desired for _, p in d]
    taken = {bed: sorted(x for bd, x in blocked if bd == bed) for bed in "fb"}
    best: tuple | None = None
    # of the splits that put equally many loops on their bed, the one whose offsets keep most
    # loops on their needles (ties: the first; a cast-on, where every split ties, takes it)
    for start, a in (splits if placed and weigh_splits else splits[:1]):
        found = _offsets(desired, start, a, anchor, needles, taken)
        if found is not None and (best is None or found[0][0] > best[0][0][0]):
            best = (found, start, a)
    if best is None or (placed and best[0][0][0] == 0):
        # no place the loops agree on fits: the free room nearest the loops' mean position
        # (the anchor's, for a cast-on), so the loops that must move move least
        start, a = splits[0]
        centre = (round(sum(placed) / len(placed)) if placed else anchor) - a // 2
        found = _nearest_room(m, a, centre, needles, taken)
        if found is None:
            raise ScheduleError(f"{where}: a tube of {m} loops ({a} front, {m - a} back, half "
                                f"gauge) does not fit on the bed of {needles} needles beside "
                                "the other tubes; use a machine with more needles or a smaller "
                                "model")
        best = (found, start, a)
    (_, lo, mo), start, a = best
    b = m - a
    homes: list[Home] = [("f", 0)] * m
    for j in range(a):
        homes[(start + j) % m] = ("f", lo + j)
    for j in range(b):
        homes[(start + a + j) % m] = ("b", mo + (b - 1 - j))
    return CycleLayout(homes, start, a)


class _Room:
    """Where runs of a front slots and b back slots may go on the bed, beside ``taken``."""

    def __init__(self, a: int, b: int, needles: int, taken: dict[str, list[int]]):
        self.a, self.b, self.taken = a, b, taken
        self.max_p = needles // 2  # f(2p) <= needles
        self.max_q = (needles - 1) // 2  # b(2q+1) <= needles

    def free(self, bed: str, lo: int, hi: int) -> bool:
        """No blocked home on ``bed`` within lo … hi."""
        xs = self.taken[bed]
        i = bisect_left(xs, lo)
        return i == len(xs) or xs[i] > hi

    def fits(self, lo: int, mo: int) -> bool:
        a, b, g = self.a, self.b, TUBE_GAP
        if lo < 1 or lo + a - 1 > self.max_p:
            return False
        if b and (mo < 0 or mo + b - 1 > self.max_q):
            return False
        return self.free("f", lo - g, lo + a - 1 + g) and (
            not b or self.free("b", mo - g, mo + b - 1 + g))

    def m_window(self, lo: int) -> list[int]:
        """Back offsets whose run ends line up with the front run at ``lo``."""
        a, b = self.a, self.b
        if not b:
            return [lo]
        out = []
        for mo in range(lo - 3, lo + 3):
            left = (2 * mo + 1) - 2 * lo
            right = (2 * (mo + b - 1) + 1) - 2 * (lo + a - 1)
            if abs(left) <= EDGE_SLACK and abs(right) <= EDGE_SLACK:
                out.append(mo)
        return out


def _nearest_room(m: int, a: int, centre: int, needles: int, taken: dict[str, list[int]]
                  ) -> tuple[tuple[int, ...], int, int] | None:
    room = _Room(a, m - a, needles, taken)
    for dist in range(room.max_p + 1):
        for lo in (centre - dist, centre + dist):
            for mo in room.m_window(lo):
                if room.fits(lo, mo):
                    return (0,), lo, mo
    return None


def _offsets(desired: list[list[Home]], start: int, a: int, anchor: int, needles: int,
             taken: dict[str, list[int]]) -> tuple[tuple[int, int, int], int, int] | None:
    """(key, L, M) for one run split: the offsets most loops agree on that fit; None if none
    of the candidates fits."""
    m = len(desired)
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
    room = _Room(a, b, needles, taken)
    centre_l = anchor - a // 2
    cands_l = sorted(set(hits_l) | {mo + d for mo in hits_m for d in (-1, 0, 1)} | {centre_l})
    best: tuple | None = None
    for lo in cands_l:
        for mo in room.m_window(lo):
            if not room.fits(lo, mo):
                continue
            score = hits_l[lo] + (hits_m[mo] if b else 0)
            gaps = abs((2 * mo + 1) - 2 * lo) + abs(2 * (mo + b - 1) + 1 - 2 * (lo + a - 1))
            key = (score, -gaps, -abs(lo - centre_l))
            if best is None or key > best[0]:
                best = (key, lo, mo)
    return best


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
