"""The rows a relaxation moves (``RowLayout``), their hard constraints (``RowLimits``) and the
step that keeps them (``step_rows``): part of ``planner.trace.relax`` (conventions there).

Units: every arc here is in units of the wale period P_w, measured along the node's course
polyline in the tracer's walking direction. A row is the nodes of one polyline in arc order;
rows are numbered 0 … R − 1, polylines 0 … L − 1, nodes 0 … n − 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.knitgraph.graph import KnitGraph
from planner.trace.relax_params import RelaxError


@dataclass(frozen=True)
class RowLayout:
    """Which polyline every node lies on and where; the rows in arc order."""

    rows: tuple[np.ndarray, ...]  # R arrays: node ids of each row in arc order
    line: np.ndarray  # (n,) polyline of each node
    closed: np.ndarray  # (L,) bool: the polyline is a loop
    length: np.ndarray  # (L,) polyline length, P_w
    s0: np.ndarray  # (n,) traced arc of each node, P_w

    @property
    def row_closed(self) -> np.ndarray:
        """(R,) bool: the row's polyline is a loop."""
        return self.closed[[self.line[r[0]] for r in self.rows]]

    @property
    def last_of_row(self) -> np.ndarray:
        """(n,) bool: the node is its row's last (a closed row's closing edge starts there)."""
        last = np.zeros(len(self.line), dtype=bool)
        last[[r[-1] for r in self.rows]] = True
        return last

    def wrap(self, s: np.ndarray) -> np.ndarray:
        """(n,) arcs ``s`` of the nodes in [0, L] (``wrap_on`` their own polylines)."""
        return self.wrap_on(self.line, s)

    def wrap_on(self, line: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Arcs ``s`` on polylines ``line`` in [0, L]: closed ones modulo their length, open
        ones clipped (rounding only)."""
        L = self.length[line]
        return np.where(self.closed[line], np.mod(s, L), np.clip(s, 0.0, L))


@dataclass(frozen=True)
class RowLimits:
    """The hard constraints of every row (P_w): its gaps' floors and an open row's ends."""

    floors: tuple[np.ndarray, ...]  # R arrays: least gap of each consecutive pair, closing last
    lower: np.ndarray  # (R,) least arc of the row's first node (−inf on closed rows)
    upper: np.ndarray  # (R,) largest arc of the row's last node (+inf on closed rows)


@dataclass(frozen=True)
class RowStep:
    """Arcs after one step (``step_rows``) and which rows it had to shorten."""

    arcs: np.ndarray  # (n,) P_w
    limited: np.ndarray  # (R,) bool: the row stopped short of its target


def row_layout(g: KnitGraph, line: np.ndarray, arc: np.ndarray, closed: np.ndarray,
               length: np.ndarray, period_w: float) -> RowLayout:
    """The rows of a traced graph: node ids of every course polyline ``line`` in order of
    ``arc`` (model units, as ``length``), checked against the row links (``RelaxError``
    otherwise); arcs and lengths divided by ``period_w``."""
    order = np.lexsort((arc, line))
    cuts = np.nonzero(np.diff(line[order]))[0] + 1
    rows = tuple(np.split(order, cuts))
    for r in rows:
        if len(r) > 1 and not np.array_equal(g.row_out[r[:-1]], r[1:]):
            raise RelaxError(f"relax: the nodes of course polyline {line[r[0]]} are not linked "
                             "in arc order")
    return RowLayout(rows, line, closed, length / period_w, arc / period_w)


def traced_gaps(layout: RowLayout) -> list[np.ndarray]:
    """Per row, the traced gaps s⁰_b − s⁰_a of consecutive nodes (P_w), a closed row's
    closing gap ``s⁰_first + L − s⁰_last`` last; empty for one-node rows."""
    s0, gaps = layout.s0, []
    for r in layout.rows:
        if len(r) < 2:
            gaps.append(np.zeros(0))
            continue
        gap = s0[r[1:]] - s0[r[:-1]]
        lid = layout.line[r[0]]
        if layout.closed[lid]:
            gap = np.append(gap, s0[r[0]] + layout.length[lid] - s0[r[-1]])
        gaps.append(gap)
    return gaps


def row_limits(layout: RowLayout, min_gap: float, end_margin: float) -> RowLimits:
    """Every gap stays ≥ min(its traced gap, ``min_gap``); an open row's first node stays ≥
    min(s⁰_first, ``end_margin``) and its last ≤ max(s⁰_last, L − ``end_margin``) (P_w). The
    traced arcs satisfy all of them."""
    floors = tuple(np.minimum(gp, min_gap) for gp in traced_gaps(layout))
    lo, hi = [], []
    for r in layout.rows:
        lid = layout.line[r[0]]
        if layout.closed[lid]:
            lo.append(-np.inf)
            hi.append(np.inf)
        else:
            lo.append(min(layout.s0[r[0]], end_margin))
            hi.append(max(layout.s0[r[-1]], layout.length[lid] - end_margin))
    return RowLimits(floors, np.array(lo), np.array(hi))


def step_rows(layout: RowLayout, limits: RowLimits, s: np.ndarray, target: np.ndarray
              ) -> RowStep:
    """Move each row from arcs ``s`` towards ``target`` by the largest t ≤ 1 that keeps its
    ``limits`` (t from the gaps of every row, closing gap last, and its ends; all rows at
    once). ``s`` must satisfy the limits; the result does too."""
    rows, Lp, line = layout.rows, layout.length, layout.line
    k_of = np.repeat(np.arange(len(rows)), [len(r) for r in rows])
    nodes = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    lim = np.full(len(rows), np.inf)
    many = np.array([len(r) > 1 for r in rows], dtype=bool)
    if many.any():
        same = k_of[:-1] == k_of[1:]
        a, b, kg = nodes[:-1][same], nodes[1:][same], k_of[1:][same]
        cur, new = s[b] - s[a], target[b] - target[a]
        cl = np.flatnonzero(many & layout.row_closed)
        if len(cl):  # closing gap of each closed row, after its other gaps
            r0 = np.array([rows[k][0] for k in cl.tolist()], dtype=np.int64)
            r1 = np.array([rows[k][-1] for k in cl.tolist()], dtype=np.int64)
            L = Lp[line[r0]]
            cur = np.concatenate([cur, s[r0] + L - s[r1]])
            new = np.concatenate([new, target[r0] + L - target[r1]])
            kg = np.concatenate([kg, cl])
        o = np.argsort(kg, kind="stable")
        cur, new, kg = cur[o], new[o], kg[o]
        floor = np.concatenate([limits.floors[k] for k in np.flatnonzero(many).tolist()])
        bad = new < floor
        np.minimum.at(lim, kg[bad], (cur[bad] - floor[bad]) / (cur[bad] - new[bad]))
    first = np.array([r[0] for r in rows], dtype=np.int64)
    last = np.array([r[-1] for r in rows], dtype=np.int64)
    lower, upper = limits.lower, limits.upper
    lo = target[first] < lower
    lim[lo] = np.minimum(lim[lo], (s[first][lo] - lower[lo]) / (s[first][lo]
                                                                 - target[first][lo]))
    hi = target[last] > upper
    lim[hi] = np.minimum(lim[hi], (upper[hi] - s[last][hi]) / (target[last][hi]
                                                               - s[last][hi]))
    t = np.where(np.isfinite(lim), np.clip(lim, 0.0, 1.0), 1.0)
    out = s.copy()
    out[nodes] = s[nodes] + t[k_of] * (target[nodes] - s[nodes])
    return RowStep(out, t < 1.0)
