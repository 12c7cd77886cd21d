"""Joining a wale end to the nearest free wale neighbour of its row neighbours (the tracer's
increase and decrease fix-up; rules in ``planner.trace.tracer``'s docstring).

``join_wale_end`` works on a ``KnitGraph`` (the repair pass calls it there, a few times per
graph). The tracer's first passes call it thousands of times on one graph, so ``WaleJoins``
does the same join on plain-list copies of the links (NumPy element access costs more than
the join itself), writing every link it makes to both, so the graph and the copies stay
equal; a caller that changes the graph by other means takes new copies (``WaleJoins(g)``).
"""

from __future__ import annotations

import math

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace.texture import TraceError
from planner.trace.tolerances import NEAR_TIE


def join_wale_end(g: KnitGraph, u: int, up: bool) -> int:
    """Link a wale end u to the nearest wale neighbour (above if ``up``, else below) of its
    row neighbours that has a free slot: 1 if linked, −1 if every one is taken, 0 if there
    is none at all (u is in the first or last row, where a wale just starts or ends)."""
    nbr, own = (g.col_out, g.col_in) if up else (g.col_in, g.col_out)
    # (one gather for all row neighbours: their slots in order, as a loop over them reads)
    near = [v for v in nbr[_row_near(g, u)].ravel().tolist() if v != NONE and v != u]
    # slot 0 fills first, so a free slot 1 means fewer than two links
    free = own[near, 1].tolist() if near else []
    cand = list(dict.fromkeys(v for v, f in zip(near, free, strict=True) if f == NONE))
    if cand and nbr[u, 1] == NONE:
        v = cand[0] if len(cand) == 1 else nearest(g.positions, u, cand)
        if up:
            link_wale(g, u, v)
        else:
            link_wale(g, v, u)
        return 1
    return -1 if near else 0


def _row_near(g: KnitGraph, i: int) -> list[int]:
    """The row neighbours of node i, then the next ones out (when the nearest are taken)."""
    a, b = int(g.row_in[i]), int(g.row_out[i])
    near = [n for n in (a, b) if n != NONE]
    far = [int(g.row_in[a]) if a != NONE else NONE, int(g.row_out[b]) if b != NONE else NONE]
    return near + [n for n in far if n != NONE and n != i and n not in near]


class WaleJoins:
    """``join_wale_end`` on list copies of g's links (module docstring)."""

    def __init__(self, g: KnitGraph):
        self.g = g
        self.row_in, self.row_out = g.row_in.tolist(), g.row_out.tolist()
        # slots flat (node v's at 2 v, 2 v + 1): one list, not a list per node
        self.col_in, self.col_out = g.col_in.ravel().tolist(), g.col_out.ravel().tolist()

    def join(self, u: int, up: bool) -> int:
        """``join_wale_end(self.g, u, up)``."""
        nbr, own = (self.col_out, self.col_in) if up else (self.col_in, self.col_out)
        near = [v for nb in self._row_near(u) for v in nbr[2 * nb:2 * nb + 2]
                if v != NONE and v != u]
        # slot 0 fills first, so a free slot 1 means fewer than two links
        cand = list(dict.fromkeys(v for v in near if own[2 * v + 1] == NONE))
        if cand and nbr[2 * u + 1] == NONE:
            v = cand[0] if len(cand) == 1 else nearest(self.g.positions, u, cand)
            if up:
                self.link(u, v)
            else:
                self.link(v, u)
            return 1
        return -1 if near else 0

    def link(self, a: int, b: int) -> None:
        """``link_wale(self.g, a, b)``, in the copies too."""
        link_wale(self.g, a, b)
        self.col_out[2 * a + (self.col_out[2 * a] != NONE)] = b
        self.col_in[2 * b + (self.col_in[2 * b] != NONE)] = a

    def _row_near(self, i: int) -> list[int]:
        """The row neighbours of node i, then the next ones out (when the nearest are
        taken)."""
        a, b = self.row_in[i], self.row_out[i]
        near = [n for n in (a, b) if n != NONE]
        far = [self.row_in[a] if a != NONE else NONE, self.row_out[b] if b != NONE else NONE]
        return near + [n for n in far if n != NONE and n != i and n not in near]


def nearest(pos: np.ndarray, u: int, cand: list[int]) -> int:
    """The first of the nearest candidates to node u (3-D distance); a near tie is settled
    by the 1-D norms one by one, as a plain ``min`` would."""
    *rows, (ux, uy, uz) = pos[cand + [u]].tolist()
    # np.linalg.norm(pos[cand] - pos[u], axis=1) bit for bit (NumPy sums each row's squares
    # left to right: test_trace_rounding), in plain floats: few candidates, so Python picks
    # the two smallest and the first minimum cheaper than NumPy would
    d = [math.sqrt(((x - ux) * (x - ux) + (y - uy) * (y - uy)) + (z - uz) * (z - uz))
         for x, y, z in rows]
    first, second = sorted(d)[:2]
    if second - first > NEAR_TIE * second:
        return cand[d.index(first)]
    return min(cand, key=lambda c: np.linalg.norm(pos[c] - pos[u]))


def link_wale(g: KnitGraph, a: int, b: int) -> None:
    """A wale edge a -> b in the first free col_out slot of a and col_in slot of b."""
    sa = 0 if g.col_out[a, 0] == NONE else 1
    sb = 0 if g.col_in[b, 0] == NONE else 1
    if g.col_out[a, sa] != NONE or g.col_in[b, sb] != NONE:
        raise TraceError(f"internal: node {a} or {b} has no free wale slot")
    g.col_out[a, sa] = b
    g.col_in[b, sb] = a
