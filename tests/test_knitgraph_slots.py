"""``check.earlier_along_rows`` (every pair at once) against ``earlier_along_row`` (one pair)
on random rows with shuffled ids, over every ordered pair of nodes of one row (neighbours
across the seam of closed rows included)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.knitgraph.check import earlier_along_row, earlier_along_rows
from planner.knitgraph.graph import NONE, KnitGraph, order_places


@pytest.mark.parametrize("seed", range(10))
def test_pairwise_order_is_the_one_pair_order(seed):
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 8, 12).tolist()
    n = sum(sizes)
    ids = rng.permutation(n).tolist()
    g = KnitGraph(np.zeros((n, 3)), np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    at = 0
    for m in sizes:
        row = ids[at:at + m]
        at += m
        for a, b in zip(row, row[1:] + ([row[0]] if rng.random() < 0.5 else []), strict=False):
            g.row_out[a], g.row_in[b] = b, a
    row_id, pos = order_places(n, *g.row_order())
    a, b = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n)))
    same = (row_id[a] == row_id[b]) & (a != b)
    a, b = a[same], b[same]
    want = [earlier_along_row(g, x, y, pos) for x, y in zip(a.tolist(), b.tolist(), strict=True)]
    assert earlier_along_rows(g, a, b, pos).tolist() == want
    assert any(want) and not all(want)
