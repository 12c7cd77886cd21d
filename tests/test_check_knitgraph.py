"""Knittability check and helix detector (knitgraph.check / helix, ``knit-station check``)."""

from __future__ import annotations

import numpy as np
import pytest
from material import KNITGRAPHS

from planner.knitgraph import NONE, KnitGraph, read_knitgraph, write_knitgraph
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.helix import find_helices
from station.cli import main


def _graph(n: int) -> KnitGraph:
    return KnitGraph(np.zeros((n, 3)), np.full(n, NONE), np.full(n, NONE),
                     np.full((n, 2), NONE), np.full((n, 2), NONE))


def _row(g: KnitGraph, nodes: list[int], closed: bool) -> None:
    for a, b in zip(nodes, nodes[1:] + ([nodes[0]] if closed else []), strict=False):
        g.row_out[a] = b
        g.row_in[b] = a


def _wale(g: KnitGraph, u: int, v: int) -> None:
    g.col_out[u, 0 if g.col_out[u, 0] == NONE else 1] = v
    g.col_in[v, 0 if g.col_in[v, 0] == NONE else 1] = u


def spiral(per_turn: int = 12, turns: int = 4) -> KnitGraph:
    """One row winding ``turns`` times up a tube, each node feeding the one a turn above."""
    n = per_turn * turns
    g = _graph(n)
    t = np.arange(n) * 2 * np.pi / per_turn
    g.positions[:] = np.column_stack([np.cos(t), np.sin(t), np.arange(n) / per_turn])
    _row(g, list(range(n)), closed=False)
    for i in range(n - per_turn):
        _wale(g, i, i + per_turn)
    return g


def tube(per_row: int = 8, rows: int = 5) -> KnitGraph:
    g = _graph(per_row * rows)
    for r in range(rows):
        _row(g, list(range(r * per_row, (r + 1) * per_row)), closed=True)
        if r:
            for a in range(per_row):
                _wale(g, (r - 1) * per_row + a, r * per_row + a)
    return g


def test_spiral_row_is_a_helix():
    g = spiral()
    rep = check_knitgraph(g)
    assert not rep.ok
    assert rep.rows == 1 and rep.open_rows == 1
    assert len(rep.helices) == 1
    h = rep.helices[0]
    assert h.rows == [0] and h.nodes == g.n
    (u, v), = h.wale_path
    assert v == u + 12  # the wale edge that climbs one turn and lands on the same row


def test_cycle_through_two_rows_is_a_helix():
    g = _graph(4)
    _row(g, [0, 1], closed=False)
    _row(g, [2, 3], closed=False)
    _wale(g, 0, 2)
    _wale(g, 3, 1)
    helices = find_helices(g, row_ends=[(5, 7), (9, -1)])
    assert len(helices) == 1
    h = helices[0]
    assert h.rows == [0, 1]
    assert len(h.wale_path) == 2
    assert {h.wale_path[0][0], h.wale_path[1][0]} == {0, 3}
    assert h.birth_faces == [5, 9] and h.death_faces == [7]


def test_plain_tube_is_knittable():
    rep = check_knitgraph(tube())
    assert rep.ok, rep.lines()
    assert rep.rows == 5 and rep.closed_rows == 5 and rep.helices == []


@pytest.mark.parametrize("name", ["sock-cut.txt", "elbow.txt"])
def test_shared_graphs_pass(name):
    g = read_knitgraph(KNITGRAPHS / name)
    rep = check_knitgraph(g)
    assert rep.ok, rep.lines()
    assert rep.nodes == g.n
    assert rep.increases + rep.decreases > 0  # both fixtures shape their tubes


def test_swapped_increase_slots_are_reported():
    g = read_knitgraph(KNITGRAPHS / "sock-cut.txt")
    i = int(np.nonzero((g.col_out != NONE).all(axis=1))[0][0])
    g.col_out[i] = g.col_out[i, ::-1]
    rep = check_knitgraph(g)
    assert not rep.ok
    assert [p.kind for p in rep.problems] == ["slot"] and rep.problems[0].node == i


def test_non_mutual_and_self_links_are_reported():
    g = tube(4, 2)
    g.row_out[0] = 2  # 2.row_in stays 1
    g.col_out[5, 1] = 5
    rep = check_knitgraph(g)
    kinds = {(p.kind, p.node) for p in rep.problems}
    assert ("link", 0) in kinds and ("link", 5) in kinds
    assert not rep.ok


def test_duplicate_col_entry_is_reported():
    g = tube(4, 2)
    g.col_out[0, 1] = g.col_out[0, 0]
    rep = check_knitgraph(g)
    assert any(p.kind == "link" and p.node == 0 and "twice" in p.message for p in rep.problems)


def test_cli_exit_codes(tmp_path, capsys):
    assert main(["check", str(KNITGRAPHS / "elbow.txt")]) == 0
    assert "knittable" in capsys.readouterr().out
    path = tmp_path / "spiral.txt"
    write_knitgraph(spiral(), path)
    assert main(["check", str(path)]) == 3
    out = capsys.readouterr().out
    assert "NOT knittable" in out and "helix through row(s) [0]" in out


def test_cli_names_the_line_of_a_bad_file(tmp_path, capsys):
    path = tmp_path / "bad.txt"
    path.write_text("0 0 0 0 -1 -1 -1 -1 -1\n")
    assert main(["check", str(path)]) == 3
    assert f"{path}:1:" in capsys.readouterr().err
