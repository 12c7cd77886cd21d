"""The tracer's wale joins on list copies (``joins.WaleJoins``) against ``join_wale_end`` on
the graph itself: the same verdicts and the same links, join after join, on random stacks of
rows with random wale links and grid positions (so that distance ties occur)."""

from __future__ import annotations

import numpy as np
import pytest

from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace.joins import WaleJoins, join_wale_end, link_wale


def _random_stack(rng: np.random.Generator) -> KnitGraph:
    """4–7 rows of 3–9 nodes (some closed), each node linked up at random, ids shuffled."""
    sizes = rng.integers(3, 10, int(rng.integers(4, 8))).tolist()
    n = sum(sizes)
    ids = rng.permutation(n)
    pos = np.zeros((n, 3))
    g = KnitGraph(pos, np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    rows, at = [], 0
    for r, m in enumerate(sizes):
        row = ids[at:at + m].tolist()
        at += m
        closed = rng.random() < 0.5
        for a, b in zip(row, row[1:] + ([row[0]] if closed else []), strict=False):
            g.row_out[a], g.row_in[b] = b, a
        g.positions[row] = np.column_stack([rng.integers(0, 4, m), np.full(m, r),
                                            rng.integers(0, 2, m)])
        rows.append(row)
    for low, high in zip(rows, rows[1:], strict=False):
        for u in low:
            if rng.random() < 0.6:
                v = high[int(rng.integers(0, len(high)))]
                if NONE in g.col_out[u] and NONE in g.col_in[v] and v not in g.col_out[u]:
                    link_wale(g, u, v)
    return g


def _copy(g: KnitGraph) -> KnitGraph:
    return KnitGraph(g.positions.copy(), g.row_in.copy(), g.row_out.copy(), g.col_in.copy(),
                     g.col_out.copy())


@pytest.mark.parametrize("seed", range(30))
def test_list_joins_make_the_graph_joins(seed):
    rng = np.random.default_rng(seed)
    g = _random_stack(rng)
    h = _copy(g)
    joins = WaleJoins(h)
    verdicts = set()
    for _ in range(3 * g.n):
        u, up = int(rng.integers(0, g.n)), bool(rng.random() < 0.5)
        want = join_wale_end(g, u, up)
        assert joins.join(u, up) == want
        verdicts.add(want)
        assert np.array_equal(h.col_in, g.col_in) and np.array_equal(h.col_out, g.col_out)
        assert joins.col_out == g.col_out.ravel().tolist()  # the copies follow the links
        assert joins.col_in == g.col_in.ravel().tolist()
    assert 1 in verdicts  # the walk made links (the comparison is not vacuous)
