"""Row numbering of the helix detector (``helix.row_numbers``) against the row walk of
``KnitGraph.row_order``, and the helices it reports against a brute-force reachability test,
on random graphs of chains, cycles and lone nodes with shuffled ids."""

from __future__ import annotations

import numpy as np
import pytest

from planner.knitgraph import NONE, KnitGraph
from planner.knitgraph.graph import order_places
from planner.knitgraph.helix import find_helices, row_digraph, row_numbers


def _random_graph(rng: np.random.Generator, n_rows: int, wales: int) -> KnitGraph:
    """Rows of 1–6 nodes (about half closed) on shuffled ids, random wale edges (≤ 2 per
    slot side, no duplicates)."""
    sizes = rng.integers(1, 7, n_rows)
    n = int(sizes.sum())
    ids = rng.permutation(n)
    g = KnitGraph(np.zeros((n, 3)), np.full(n, NONE), np.full(n, NONE),
                  np.full((n, 2), NONE), np.full((n, 2), NONE))
    at = 0
    for m in sizes.tolist():
        row = ids[at:at + m].tolist()
        at += m
        closed = m > 1 and rng.random() < 0.5
        for a, b in zip(row, row[1:] + ([row[0]] if closed else []), strict=False):
            g.row_out[a], g.row_in[b] = b, a
    for _ in range(wales):
        u, v = (int(x) for x in rng.integers(0, n, 2))
        if u == v or v in g.col_out[u] or NONE not in g.col_out[u] or NONE not in g.col_in[v]:
            continue
        g.col_out[u, 0 if g.col_out[u, 0] == NONE else 1] = v
        g.col_in[v, 0 if g.col_in[v, 0] == NONE else 1] = u
    return g


@pytest.mark.parametrize("seed", range(20))
def test_row_numbers_match_the_row_walk(seed):
    g = _random_graph(np.random.default_rng(seed), 30, 0)
    order, lengths = g.row_order()
    row_of, sizes = row_numbers(g)
    assert np.array_equal(row_of, order_places(g.n, order, lengths)[0])
    assert np.array_equal(sizes, lengths)
    assert np.array_equal(row_digraph(g)[0], g.row_of())


def test_row_numbers_fall_back_to_the_walk_on_non_mutual_links():
    g = _random_graph(np.random.default_rng(7), 10, 0)
    i = int(np.flatnonzero(g.row_out != NONE)[0])
    g.row_in[g.row_out[i]] = NONE  # i still points on, but its successor now starts a row
    order, lengths = g.row_order()
    row_of, sizes = row_numbers(g)
    assert np.array_equal(row_of, order_places(g.n, order, lengths)[0])
    assert np.array_equal(sizes, lengths)


def _reach(nr: int, arcs: np.ndarray) -> np.ndarray:
    """Transitive closure of the row digraph (boolean (nr, nr), paths of length ≥ 1)."""
    r = np.zeros((nr, nr), dtype=bool)
    r[arcs[:, 0], arcs[:, 1]] = True
    for k in range(nr):
        r |= r[:, k:k + 1] & r[k:k + 1, :]
    return r


@pytest.mark.parametrize("seed", range(12))
def test_helices_are_exactly_the_cyclic_row_groups(seed):
    g = _random_graph(np.random.default_rng(100 + seed), 25, 30)
    row_of, arcs = row_digraph(g)
    nr = int(row_of.max()) + 1
    reach = _reach(nr, arcs)
    on_cycle = np.flatnonzero(np.diag(reach))
    helices = find_helices(g)
    got = sorted(r for h in helices for r in h.rows)
    assert got == on_cycle.tolist()
    firsts = [h.rows[0] for h in helices]
    assert firsts == sorted(firsts)
    sizes = np.bincount(row_of, minlength=nr)
    for h in helices:
        assert h.rows == sorted(h.rows)
        assert all(reach[a, b] for a in h.rows for b in h.rows)  # one strong group
        assert h.nodes == int(sizes[h.rows].sum())
        # the wale path is a closed walk of rows: each edge ends on the row the next starts
        rows = [(int(row_of[u]), int(row_of[v])) for u, v in h.wale_path]
        assert rows and all(b == c for (_, b), (c, _) in zip(rows, rows[1:] + rows[:1],
                                                             strict=True))
        assert all(v in g.col_out[u] for u, v in h.wale_path)
