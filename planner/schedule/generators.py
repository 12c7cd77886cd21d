"""Small knit graphs built in code: tubes, tapers, heels, splits, side branches, merges,
short rows across tubes and a helix (for tests and benchmarks).

Conventions as in ``planner.knitgraph.graph``: rows run in ``row_out`` order, wale links go up
(earlier to later), and in each col pair slot 0 is the node earlier along its row. Positions are
a cylinder of radius ``width / (2π)`` (one unit per stitch round the tube), one unit per row up
``y``; they only matter for pictures.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph


class GraphMaker:
    """Accumulates nodes and links, then makes a ``KnitGraph``."""

    def __init__(self) -> None:
        self.pos: list[tuple[float, float, float]] = []
        self.row_out: list[int] = []
        self.row_in: list[int] = []
        self.col_in: list[list[int]] = []
        self.col_out: list[list[int]] = []

    def row(self, count: int, y: float, *, closed: bool, phase: float = 0.0,
            width: int | None = None) -> list[int]:
        """Add ``count`` nodes linked as a row (a cycle if ``closed``)."""
        width = width or count
        radius = max(width, 1) / (2 * math.pi)
        ids = []
        for i in range(count):
            a = 2 * math.pi * (i + phase) / max(width, 1)
            self.pos.append((radius * math.cos(a), y, radius * math.sin(a)))
            self.row_in.append(NONE)
            self.row_out.append(NONE)
            self.col_in.append([])
            self.col_out.append([])
            ids.append(len(self.pos) - 1)
        for a, b in zip(ids, ids[1:], strict=False):
            self.row_out[a], self.row_in[b] = b, a
        if closed and count > 1:
            self.row_out[ids[-1]], self.row_in[ids[0]] = ids[0], ids[-1]
        return ids

    def wale(self, u: int, v: int) -> None:
        """Link u (below) to v (above); call in row order so slot 0 is the earlier node."""
        self.col_out[u].append(v)
        self.col_in[v].append(u)

    def connect(self, lower: list[int], upper: list[int]) -> None:
        """Wale links from ``lower`` to ``upper`` (same direction); the difference in length
        becomes decreases (upper nodes with two parents) or increases, spread evenly and kept
        away from the rows' seams."""
        n0, n1 = len(lower), len(upper)
        if n0 == n1:
            for u, v in zip(lower, upper, strict=True):
                self.wale(u, v)
            return
        few, many = (upper, lower) if n1 < n0 else (lower, upper)
        extra = len(many) - len(few)
        if extra > len(few) - 2:
            raise ValueError(f"cannot join rows of {n0} and {n1} nodes with single "
                             "increases/decreases")
        doubles = {1 + (2 * k + 1) * (len(few) - 2) // (2 * extra) for k in range(extra)}
        j = 0
        for i, f in enumerate(few):
            group = many[j:j + (2 if i in doubles else 1)]
            j += len(group)
            for g in group:
                if n1 < n0:
                    self.wale(g, f)
                else:
                    self.wale(f, g)
        assert j == len(many)

    def tube(self, around: int, rows: int, y0: float = 0.0) -> list[int]:
        """``rows`` closed rows of ``around`` nodes linked straight up; returns the top row."""
        prev: list[int] = []
        for y in range(rows):
            row = self.row(around, y0 + y, closed=True)
            if prev:
                self.connect(prev, row)
            prev = row
        return prev

    def graph(self) -> KnitGraph:
        n = len(self.pos)

        def pairs(lists: list[list[int]]) -> np.ndarray:
            out = np.full((n, 2), NONE, dtype=np.int64)
            for i, xs in enumerate(lists):
                out[i, :len(xs)] = xs
            return out

        return KnitGraph(np.array(self.pos, dtype=float).reshape(n, 3), np.array(self.row_in),
                         np.array(self.row_out), pairs(self.col_in), pairs(self.col_out))


def tube(around: int, rows: int) -> KnitGraph:
    """A straight tube: ``rows`` closed rows of ``around`` nodes."""
    return taper([around] * rows)


def taper(widths: list[int]) -> KnitGraph:
    """A tube whose row k has ``widths[k]`` nodes (decreases or increases in between)."""
    gm = GraphMaker()
    prev = None
    for y, w in enumerate(widths):
        row = gm.row(w, float(y), closed=True)
        if prev is not None:
            gm.connect(prev, row)
        prev = row
    return gm.graph()


def heel(around: int, before: int, short: list[int], after: int) -> KnitGraph:
    """A tube with a stack of short rows (a heel): ``before`` closed rows, short rows of the
    given lengths, each centred on the one below, then ``after`` closed rows."""
    gm = GraphMaker()
    base = None
    y = 0.0
    for _ in range(before):
        row = gm.row(around, y, closed=True)
        if base is not None:
            gm.connect(base, row)
        base = row
        y += 1
    assert base is not None
    top = list(base)  # the topmost row's node above every position round the tube
    below = list(range(1, 1 + short[0]))  # positions round the tube under the short row
    for k, length in enumerate(short):
        if k:
            off = (len(below) - length) // 2
            below = below[off:off + length]
        row = gm.row(length, y, closed=False, phase=below[0], width=around)
        for pos, v in zip(below, row, strict=True):
            gm.wale(top[pos], v)
            top[pos] = v
        y += 1
    for _ in range(after):
        row = gm.row(around, y, closed=True)
        for pos, v in enumerate(row):
            gm.wale(top[pos], v)
        top = row
        y += 1
    return gm.graph()


def split(around: int, trunk: int, branch: int) -> KnitGraph:
    """A tube of ``around`` nodes (``trunk`` rows) that splits into two tubes of half the
    nodes each (``branch`` rows each): the left half of the tube and the right half."""
    if around % 2 or around < 4:
        raise ValueError("a split tube needs an even number of nodes, at least 4")
    gm = GraphMaker()
    prev = gm.tube(around, trunk)
    k = around // 2
    left = [prev[(i - k // 2) % around] for i in range(k)]
    right = [prev[(i + k - k // 2) % around] for i in range(k)]
    for half in (left, right):
        below = half
        for y in range(branch):
            row = gm.row(k, float(trunk + y), closed=True)
            gm.connect(below, row)
            below = row
    return gm.graph()


def cactus(around: int, trunk: int, branch: int, top: int) -> KnitGraph:
    """A trunk of ``around`` nodes (``trunk`` rows) that splits into two branches, each
    tapering from ``around / 2`` to ``top`` nodes over ``branch`` rows and bound off there."""
    if around % 2 or top > around // 2 or top < 3:
        raise ValueError("cactus: around must be even and 3 <= top <= around / 2")
    gm = GraphMaker()
    prev = gm.tube(around, trunk)
    k = around // 2
    halves = ([prev[(i - k // 2) % around] for i in range(k)],
              [prev[(i + k - k // 2) % around] for i in range(k)])
    for half in halves:
        below = half
        for y in range(branch):
            width = round(k + (top - k) * (y + 1) / branch)
            row = gm.row(width, float(trunk + y), closed=True)
            gm.connect(below, row)
            below = row
    return gm.graph()


def merge(around: int, branch: int, trunk: int) -> KnitGraph:
    """Two tubes of ``around`` nodes each (``branch`` rows, each cast on) that join into one
    tube of twice the nodes (``trunk`` rows): the split turned upside down."""
    gm = GraphMaker()
    tops = []
    for side in range(2):
        below = None
        for y in range(branch):
            row = gm.row(around, float(y), closed=True, phase=side * around)
            if below is not None:
                gm.connect(below, row)
            below = row
        tops.append(below)
    assert tops[0] is not None and tops[1] is not None
    k = around
    # the joined course runs along the front of both tubes and back along their backs: the
    # first half of each tube's row is its front, the second half its back
    joined = gm.row(2 * k, float(branch), closed=True, width=2 * k)
    a, b = tops
    lower = a[:k // 2] + b + a[k // 2:]
    gm.connect(lower, joined)
    below = joined
    for y in range(1, trunk):
        row = gm.row(2 * k, float(branch + y), closed=True)
        gm.connect(below, row)
        below = row
    return gm.graph()


def bridge(around: int, trunk: int, branch: int, short: int) -> KnitGraph:
    """A split (``split(around, trunk, 1)``) whose two branch tubes are joined by a short row
    across the crotch: ``short`` nodes over the end of the left branch's row, then ``short``
    over the start of the right branch's (the two meet at the crotch), after which each
    branch goes on in the round for ``branch`` rows."""
    k = around // 2
    if around % 2 or around < 4 or not 1 <= short < k:
        raise ValueError("bridge: around must be even (at least 4) and 1 <= short < around / 2")
    gm = GraphMaker()
    prev = gm.tube(around, trunk)
    halves = []
    for off in (-(k // 2), k - k // 2):
        row = gm.row(k, float(trunk), closed=True)
        gm.connect([prev[(i + off) % around] for i in range(k)], row)
        halves.append(row)
    left, right = halves
    under = left[k - short:] + right[:short]
    row = gm.row(2 * short, float(trunk + 1), closed=False, width=around)
    gm.connect(under, row)
    tops = [left[:k - short] + row[:short], row[short:] + right[short:]]
    for below in tops:
        for y in range(branch):
            nxt = gm.row(k, float(trunk + 2 + y), closed=True)
            gm.connect(below, nxt)
            below = nxt
    return gm.graph()


def side_branch(around: int, trunk: int, first: int, take: int, rows: int) -> KnitGraph:
    """A tube of ``around`` nodes (``trunk`` rows) that a branch leaves: the ``take`` nodes
    from index ``first`` of its top row (cyclic) go on as a tube of their own, the rest as a
    tube of ``around - take``; ``rows`` rows each."""
    if not 3 <= take <= around - 3:
        raise ValueError("side_branch: 3 <= take <= around - 3 (both tubes need 3 nodes)")
    gm = GraphMaker()
    top = gm.tube(around, trunk)
    ring = top[first % around:] + top[:first % around]
    for part in (ring[:take], ring[take:]):
        below = part
        for y in range(rows):
            row = gm.row(len(part), float(trunk + y), closed=True)
            gm.connect(below, row)
            below = row
    return gm.graph()


def lone_start(around: int, rows: int, short: int) -> KnitGraph:
    """A tube (``rows`` rows of ``around``) with a short row of ``short`` nodes on it whose
    middle node is knit not on the tube but on a node cast on by itself (a one-node row
    without wale parents: a wale the planner starts below the short row); a closed row
    follows."""
    if not 3 <= short <= around:
        raise ValueError("lone_start: 3 <= short <= around")
    gm = GraphMaker()
    below: list[int] = []
    for y in range(rows):
        row = gm.row(around, float(y), closed=True)
        if below:
            gm.connect(below, row)
        below = row
    lone = gm.row(1, float(rows - 1), closed=False, phase=short / 2, width=around)[0]
    sr = gm.row(short, float(rows), closed=False, width=around)
    mid = short // 2
    # the short row's nodes over the tube's first short - 1 loops, the lone node in between
    under = below[:mid] + [lone] + below[mid:short - 1]
    gm.connect(under, sr)
    last = gm.row(around + 1, float(rows + 1), closed=True)
    gm.connect(sr + below[short - 1:], last)
    return gm.graph()


def helix(around: int, turns: int) -> KnitGraph:
    """One open chain wound ``turns`` times, each node knit on the node one turn below: the
    row feeds itself, a helix."""
    gm = GraphMaker()
    row = gm.row(around * turns, 0.0, closed=False, width=around)
    for i in range(around, len(row)):
        gm.wale(row[i - around], row[i])
    return gm.graph()


#: one small graph of each kind, by name: the programs the suite and ``benchmarks.programs``
#: run through the virtual bed and the peer oracle
SAMPLES: dict[str, Callable[[], KnitGraph]] = {
    "tube": lambda: tube(12, 6),
    "taper": lambda: taper([16, 14, 12, 10, 8]),
    "heel": lambda: heel(16, 3, [8, 6, 4], 3),
    "split": lambda: split(16, 4, 4),
    "cactus": lambda: cactus(16, 3, 4, 4),
    "merge": lambda: merge(8, 3, 3),
    "bridge": lambda: bridge(16, 3, 3, 2),
    "side-branch": lambda: side_branch(16, 3, 2, 6, 3),
    "lone-start": lambda: lone_start(12, 3, 5),
}
