"""A decrease with no free node above moves down a row (``tracer._lower_stuck``).

Hand-made flat rows: row C (7 nodes) feeds row A (7 nodes) one to one; in row B above, the
successors of A3's row neighbours (and of the next ones out) have two wale parents each, so
the wale end A3 cannot decrease: left so, it would be a loop with no child held to the
bind-off. Lowered, A3 leaves its row and C3 decreases into A2 or A4 instead.
"""

from __future__ import annotations

import numpy as np

from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace.tracer import _compact, _join, _link, _lower_stuck, _order_slots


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
        _link(g, c, 7 + c)
    for a, b in ((7, 14), (8, 15), (9, 15), (11, 16), (12, 16), (13, 17)):
        _link(g, a, b)
    return g


def test_stuck_wale_end_cannot_decrease():
    g = _rows()
    assert _join(g, 10, up=True) == -1  # A3: every successor near it has two parents
    assert (g.col_out[10] == NONE).all()


def test_stuck_decrease_moves_down_a_row():
    g = _rows()
    warnings: list[str] = []
    d_inc, d_dec, dropped = _lower_stuck(g, [(10, "in face 0")], warnings)
    assert (d_inc, d_dec, dropped, warnings) == (0, 1, [10], [])
    assert g.row_out[9] == 11 and g.row_in[11] == 9  # A2 and A4 now neighbours
    assert g.col_out[3].tolist() == [11, NONE]  # C3 into A4, the nearer
    keep = np.ones(g.n, dtype=bool)
    keep[dropped] = False
    h = _compact(g, keep)
    _order_slots(h)  # as the tracer does last
    rep = check_knitgraph(h)
    assert rep.ok and h.n == 17 and rep.decreases == 3
    assert not ((h.col_out == NONE).all(axis=1) & (h.positions[:, 1] < 2)).any()  # no held loop


def test_stuck_wale_end_over_an_increase_cancels_it():
    g = _rows()
    # C3 increases into A3 and A4; C4 is taken out (its row neighbours C3, C5 joined)
    g.col_out[4], g.col_in[11] = NONE, NONE
    _link(g, 3, 11)
    g.row_out[3], g.row_in[5] = 5, 3
    g.row_in[4] = g.row_out[4] = NONE
    warnings: list[str] = []
    d_inc, d_dec, dropped = _lower_stuck(g, [(10, "in face 0")], warnings)
    assert (d_inc, d_dec, dropped, warnings) == (1, 0, [10], [])
    assert g.col_out[3].tolist() == [11, NONE]
    keep = np.ones(g.n, dtype=bool)
    keep[[4, 10]] = False
    h = _compact(g, keep)
    _order_slots(h)
    rep = check_knitgraph(h)
    assert rep.ok and rep.increases == 0 and rep.decreases == 2


def test_stuck_decrease_beyond_the_row_limit_stays_and_warns(monkeypatch):
    import planner.trace.tracer as tracer

    monkeypatch.setattr(tracer, "LOWER_ROWS", 0)
    g = _rows()
    warnings: list[str] = []
    assert _lower_stuck(g, [(10, "in face 7")], warnings) == (0, 0, [])
    assert warnings == ["wale ending in face 7: no node to decrease into within 0 rows (a loop "
                        "with no child, held to the bind-off)"]
    assert g.row_in[10] == 9 and (g.col_out[10] == NONE).all()
