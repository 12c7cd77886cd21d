"""Knit-graph text layout: the shared fixtures read, round-trip, and bad files name the line."""

from __future__ import annotations

import numpy as np
import pytest
from material import KNITGRAPHS

from planner.errors import KnitGraphFormatError
from planner.knitgraph import parse_knitgraph, read_knitgraph
from planner.knitgraph.textio import format_knitgraph


@pytest.mark.parametrize(("name", "nodes"), [("sock-cut.txt", 126), ("elbow.txt", 692)])
def test_shared_graphs_read_and_round_trip(name, nodes):
    g = read_knitgraph(KNITGRAPHS / name)
    assert g.n == nodes
    g2 = parse_knitgraph(format_knitgraph(g))
    for a in ("row_in", "row_out", "col_in", "col_out"):
        assert np.array_equal(getattr(g, a), getattr(g2, a))
    assert np.allclose(g.positions, g2.positions)
    # every node is in exactly one row
    assert sorted(i for row in g.rows() for i in row) == list(range(g.n))


GOOD = "0 0 0 0 -1 1 -1 -1 -1 -1\n1 1 0 0 0 -1 -1 -1 -1 -1\n"


def test_non_mutual_link_names_the_line():
    bad = GOOD.replace("1 1 0 0 0 -1", "1 1 0 0 -1 -1")
    with pytest.raises(KnitGraphFormatError, match=r"^g.txt:1: node 0: row_out = 1") as info:
        parse_knitgraph(bad, source="g.txt")
    assert info.value.line == 1


def test_out_of_range_id_names_the_line():
    bad = GOOD.replace("1 1 0 0 0 -1 -1 -1 -1 -1", "1 1 0 0 0 -1 7 -1 -1 -1")
    with pytest.raises(KnitGraphFormatError, match=r":2: node 1: col_in0 = 7 is out of range"):
        parse_knitgraph(bad, source="g.txt")


def test_wrong_column_count_names_the_line():
    with pytest.raises(KnitGraphFormatError, match=r":3: expected 10 columns"):
        parse_knitgraph(GOOD + "2 0 0 0 -1\n", source="g.txt")


def test_empty_file():
    with pytest.raises(KnitGraphFormatError, match="empty"):
        parse_knitgraph("\n\n", source="g.txt")
