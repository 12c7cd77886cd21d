"""The vectorised pre-filter of the link rule misses no offender, and ``order_places`` numbers
nodes as ``KnitGraph.rows()`` lists them."""

from __future__ import annotations

import numpy as np
import pytest

from planner.knitgraph.check import check_knitgraph, link_problems, node_link_problems
from planner.knitgraph.graph import NONE, KnitGraph, order_places


def _tube(per_row: int, rows: int) -> KnitGraph:
    n = per_row * rows
    ids = np.arange(n).reshape(rows, per_row)
    row_out = np.roll(ids, -1, axis=1).ravel()
    row_in = np.roll(ids, 1, axis=1).ravel()
    col_in = np.full((n, 2), NONE)
    col_out = np.full((n, 2), NONE)
    col_out[ids[:-1].ravel(), 0] = ids[1:].ravel()
    col_in[ids[1:].ravel(), 0] = ids[:-1].ravel()
    return KnitGraph(np.zeros((n, 3)), row_in, row_out, col_in, col_out)


@pytest.mark.parametrize("seed", range(30))
def test_prefilter_finds_every_link_problem_a_full_scan_finds(seed):
    rng = np.random.default_rng(seed)
    g = _tube(int(rng.integers(2, 7)), int(rng.integers(2, 6)))
    arrays = (g.row_in, g.row_out, g.col_in.reshape(-1), g.col_out.reshape(-1))
    for _ in range(int(rng.integers(1, 6))):  # a few random edits: ids, NONE or self links
        a = arrays[int(rng.integers(4))]
        k = int(rng.integers(len(a)))
        a[k] = rng.choice([NONE, int(rng.integers(g.n)), k % g.n])
    full = [p for i in range(g.n) for p in node_link_problems(g, i)]
    fast = link_problems(g)
    assert [(p.kind, p.node, p.message) for p in fast] == \
        [(p.kind, p.node, p.message) for p in full]


def test_a_sound_graph_has_no_suspects_and_each_edit_is_found():
    g = _tube(5, 4)
    assert link_problems(g) == [] and check_knitgraph(g).ok
    g.col_in[7] = (NONE, 3)  # slot 0 empty; 3 has no col_out 7; 2 lost its partner
    kinds = [(p.kind, p.node) for p in link_problems(g)]
    assert kinds == [("link", 2), ("slot", 7), ("link", 7)]


def test_row_places_number_nodes_as_rows_lists_them():
    g = _tube(4, 3)
    g.row_out[5], g.row_in[6] = NONE, NONE  # row 1 opens into a chain 6 7 4 5
    rows = g.rows()
    assert rows[0] == [6, 7, 4, 5] and rows[1] == [0, 1, 2, 3]  # open chains come first
    order, lengths = g.row_order()
    assert order.tolist() == [i for r in rows for i in r]
    assert lengths.tolist() == [len(r) for r in rows]
    row_id, place = order_places(g.n, order, lengths)
    for r, row in enumerate(rows):
        assert row_id[row].tolist() == [r] * len(row)
        assert place[row].tolist() == list(range(len(row)))
    assert np.array_equal(row_id, g.row_of())
    missing, _ = order_places(3, np.array([0, 2]), np.array([2]))
    assert missing.tolist() == [0, NONE, 0]
