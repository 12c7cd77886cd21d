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
        n = self.n
        row_out = self.row_out.tolist()  # plain ints: the walk below is pure Python
        seen = [False] * n
        rows: list[list[int]] = []
        starts = np.flatnonzero(self.row_in == NONE).tolist()
        for s in starts + list(range(n)):
            if seen[s]:
                continue
            row = [s]
            seen[s] = True
            nxt = row_out[s]
            while nxt != NONE and not seen[nxt]:
                row.append(nxt)
                seen[nxt] = True
                nxt = row_out[nxt]
            rows.append(row)
        return rows

    def row_of(self) -> np.ndarray:
        """(n,) row index of every node, numbering as in ``rows()``."""
        return row_index(self.n, self.rows())

    def wale_edges(self) -> np.ndarray:
        """(m, 2) directed wale edges (from earlier to later knitting time)."""
        src, slot = np.nonzero(self.col_out != NONE)
        return np.column_stack([src, self.col_out[src, slot]]).astype(np.int64)

    def course_edges(self) -> np.ndarray:
        """(m, 2) course edges along the row direction."""
        src = np.nonzero(self.row_out != NONE)[0]
        return np.column_stack([src, self.row_out[src]]).astype(np.int64)



def row_index(n: int, rows: list[list[int]]) -> np.ndarray:
    """(n,) index in ``rows`` of every node (``NONE`` for a node in none)."""
    return row_places(n, rows)[0]


def row_places(n: int, rows: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    """((n,) index in ``rows`` of every node, (n,) its place along that row); ``NONE`` for a
    node in no row. A node listed twice keeps its last place, as per-row assignment would."""
    row_id = np.full(n, NONE, dtype=np.int64)
    place = np.full(n, NONE, dtype=np.int64)
    if rows:
        lens = np.fromiter((len(r) for r in rows), dtype=np.int64, count=len(rows))
        flat = np.fromiter((i for r in rows for i in r), dtype=np.int64, count=int(lens.sum()))
        row_id[flat] = np.repeat(np.arange(len(rows), dtype=np.int64), lens)
        place[flat] = np.arange(len(flat)) - np.repeat(np.cumsum(lens) - lens, lens)
    return row_id, place
