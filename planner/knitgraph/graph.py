"""Knit-graph record.

Node ``i`` is one stitch at ``positions[i]`` (mesh units). ``row_in[i]``/``row_out[i]`` are the
previous/next node along its course row; ``col_in[i, :]`` the (≤ 2) nodes below it, earlier in
knitting time, ``col_out[i, :]`` the (≤ 2) above it. ``NONE`` (−1) marks a missing link, and in
each pair a present link comes first, slot 0 being the one earlier along the row direction
(AutoKnit's rule). Two ``col_in`` make a decrease, two ``col_out`` an increase. Links are mutual.
Rows are the connected components of row links: a closed cycle (a course in the round) or an
open chain (a short row or flat course). Knittability rules (degrees, DAG of rows) are checked
in ``planner.knitgraph.check``; the record itself only guarantees shapes and id ranges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NONE = -1


@dataclass
class KnitGraph:
    """Arrays of one knit graph; n = number of nodes."""

    positions: np.ndarray  # (n, 3) float
    row_in: np.ndarray  # (n,) int, NONE if none
    row_out: np.ndarray  # (n,) int
    col_in: np.ndarray  # (n, 2) int
    col_out: np.ndarray  # (n, 2) int

    def __post_init__(self) -> None:
        n = len(self.positions)
        self.positions = np.asarray(self.positions, dtype=float).reshape(n, 3)
        self.row_in = np.asarray(self.row_in, dtype=np.int64).reshape(n)
        self.row_out = np.asarray(self.row_out, dtype=np.int64).reshape(n)
        self.col_in = np.asarray(self.col_in, dtype=np.int64).reshape(n, 2)
        self.col_out = np.asarray(self.col_out, dtype=np.int64).reshape(n, 2)
        for name in ("row_in", "row_out", "col_in", "col_out"):
            a = getattr(self, name)
            if a.size and (a.min() < NONE or a.max() >= n):
                raise ValueError(f"{name} holds an id outside 0..{n - 1} (or -1 for none)")

    @property
    def n(self) -> int:
        return len(self.positions)

    def rows(self) -> list[list[int]]:
        """Rows as node lists in row order (open chains from their start, cycles from their
        smallest id). Assumes row links are mutual with degree ≤ 1 (see ``check``)."""
        order, lengths = self.row_order()
        flat = order.tolist()
        ends = np.cumsum(lengths).tolist()
        return [flat[e - m:e] for e, m in zip(ends, lengths.tolist(), strict=True)]

    def row_order(self) -> tuple[np.ndarray, np.ndarray]:
        """``rows()`` as arrays: (every node, row after row (n,), length of every row (R,)).
        Walks the row_out links from each start (no row_in), then from each unseen id."""
        n = self.n
        row_out = self.row_out.tolist()  # plain ints: the walk is pure Python
        seen = [False] * n
        order: list[int] = []
        lengths: list[int] = []
        for s in np.flatnonzero(self.row_in == NONE).tolist() + list(range(n)):
            if seen[s]:
                continue
            begin = len(order)
            order.append(s)
            seen[s] = True
            nxt = row_out[s]
            while nxt != NONE and not seen[nxt]:
                order.append(nxt)
                seen[nxt] = True
                nxt = row_out[nxt]
            lengths.append(len(order) - begin)
        return np.array(order, dtype=np.int64), np.array(lengths, dtype=np.int64)

    def row_of(self) -> np.ndarray:
        """(n,) row index of every node, numbering as in ``rows()``."""
        return order_places(self.n, *self.row_order())[0]

    def wale_edges(self) -> np.ndarray:
        """(m, 2) directed wale edges (from earlier to later knitting time)."""
        src, slot = np.nonzero(self.col_out != NONE)
        return np.column_stack([src, self.col_out[src, slot]]).astype(np.int64)

    def course_edges(self) -> np.ndarray:
        """(m, 2) course edges along the row direction."""
        src = np.nonzero(self.row_out != NONE)[0]
        return np.column_stack([src, self.row_out[src]]).astype(np.int64)


def order_places(n: int, order: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """((n,) row of every node, (n,) its place along the row) from ``KnitGraph.row_order``;
    ``NONE`` for a node in no row."""
    row_id = np.full(n, NONE, dtype=np.int64)
    place = np.full(n, NONE, dtype=np.int64)
    row_id[order] = np.repeat(np.arange(len(lengths), dtype=np.int64), lengths)
    place[order] = np.arange(len(order)) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    return row_id, place

