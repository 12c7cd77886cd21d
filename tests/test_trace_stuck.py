"""A stuck decrease (``tracer.join_wale_end``): hand-made flat rows, row C (7 nodes) feeding row A
(7 nodes) one to one; in row B above, the successors of A3's row neighbours (and of the next
ones out) have two wale parents each, so the wale end A3 cannot decrease (−1, not 0: the
tracer then moves the decrease down a row or leaves it to the dead-end repair, instead of
taking A3 for a top-row node; ``test_trace_lowering``, ``test_trace_reroute``).
"""

from __future__ import annotations

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace.tracer import join_wale_end, link_wale


def _rows() -> KnitGraph:
    # ids: C0..C6 = 0..6 (y 0), A0..A6 = 7..13 (y 1), B: BL 14, B0 15, B1 16, BR 17 (y 2)
    pos = [(x, 0.0, 0.0) for x in range(7)] + [(x, 1.0, 0.0) for x in range(7)]
    pos += [(0.0, 2.0, 0.0), (1.5, 2.0, 0.0), (4.6, 2.0, 0.0), (6.0, 2.0, 0.0)]
    pos[3] = (3.2, 0.0, 0.0)  # C3 nearer A4 than A2
    n = len(pos)
    g = KnitGraph(np.array(pos), np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    for row in (range(0, 7), range(7, 14), range(14, 18)):
        ids = list(row)
        for a, b in zip(ids[:-1], ids[1:], strict=True):
            g.row_out[a], g.row_in[b] = b, a
    for c in range(7):
        link_wale(g, c, 7 + c)
    for a, b in ((7, 14), (8, 15), (9, 15), (11, 16), (12, 16), (13, 17)):
        link_wale(g, a, b)
    return g


def test_stuck_wale_end_cannot_decrease():
    g = _rows()
    assert join_wale_end(g, 10, up=True) == -1  # A3: every successor near it has two parents
    assert (g.col_out[10] == NONE).all()


def test_wale_end_in_a_top_row_has_nothing_to_join():
    g = _rows()
    assert join_wale_end(g, 15, up=True) == 0  # B0: no node of row B has a wale successor
