"""Dead ends (a node with no wale child in a row that goes on): the check counts and refuses
them, the tracer's repair pass (``planner.trace.reroute``) mends them.

Hand-made rows (``GraphMaker``): a tube course C feeding a course A one to one, and a course B
above A whose nodes near A's dead end already have two wale parents each; then a traced cap
(the BFF hemisphere ending at its pole, where wales converge) end to end, and the check
command in a child process.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from material import MESHES

from planner.knitgraph import write_knitgraph
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.deadends import dead_ends
from planner.knitgraph.graph import NONE, KnitGraph
from planner.schedule.generators import GraphMaker
from planner.trace.reroute import repair_dead_ends, shift_plan
from planner.trace.tracer import compact_graph, join_wale_end, order_slots


def _three_rows(links: list[tuple[int, int]], top: int, closed: bool = True
                ) -> tuple[KnitGraph, list[int], list[int], list[int]]:
    """Rows C (8), A (8) one to one, B (``top`` nodes) above A with ``links`` (A index,
    B index), made in row order."""
    gm = GraphMaker()
    c = gm.row(8, 0.0, closed=closed)
    a = gm.row(8, 1.0, closed=closed)
    b = gm.row(top, 2.0, closed=closed, width=8)
    for u, v in zip(c, a, strict=True):
        gm.wale(u, v)
    for i, j in links:
        gm.wale(a[i], b[j])
    return gm.graph(), c, a, b


def _rows_of(g: KnitGraph) -> list[list[int]]:
    return sorted(sorted(r) for r in g.rows())


def _repair(g: KnitGraph) -> list[str]:
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"at node {u}")
    order_slots(g)
    return fix.lines


def test_check_names_a_dead_end_and_refuses_the_graph():
    # A3 has no child; B0 takes A0..A2, B1 takes A4, A5 (decrease), B2 takes A6, A7
    g, _, a, _ = _three_rows([(0, 0), (1, 0), (2, 1), (4, 1), (5, 2), (6, 2), (7, 3)], 4)
    rep = check_knitgraph(g)
    assert not rep.ok and rep.dead_ends == [a[3]] and not rep.problems
    assert rep.to_dict()["dead_ends"] == [a[3]]
    assert any(f"node {a[3]} (row " in line and "dead ends: 1 node(s)" in line
               for line in rep.lines())
    assert dead_ends(g).tolist() == [a[3]]


def test_top_row_nodes_are_not_dead_ends():
    g, _, _, b = _three_rows([(i, i // 2) for i in range(8)], 4)
    rep = check_knitgraph(g)
    assert rep.ok and rep.dead_ends == []  # B is the top: bound off, not dropped
    assert all((g.col_out[v] == NONE).all() for v in b)


def test_a_stretch_left_outside_short_rows_at_the_top_is_bound_off_not_dead():
    # a tube course, then a stack of two short rows over 6 and 4 of its 10 stitches, the end:
    # the 4 stitches outside the stack (and the first short row's two ends) are the top edge
    gm = GraphMaker()
    r = gm.row(10, 0.0, closed=True)
    s1 = gm.row(6, 1.0, closed=False)
    s2 = gm.row(4, 2.0, closed=False)
    for j, v in enumerate(s1):
        gm.wale(r[2 + j], v)
    for j, v in enumerate(s2):
        gm.wale(s1[1 + j], v)
    g = gm.graph()
    rep = check_knitgraph(g)
    assert rep.ok and rep.dead_ends == [], rep.lines()


def test_a_cast_on_stitch_at_a_short_row_end_under_a_course_is_dead():
    # the cactus at P = 0.40 (before the repair): a short row (3) whose last stitch has no
    # parent and no child, while the course above runs on over it
    gm = GraphMaker()
    r = gm.row(8, 0.0, closed=True)
    s = gm.row(3, 1.0, closed=False)
    gm.wale(r[0], s[0])
    gm.wale(r[1], s[1])
    top = gm.row(7, 2.0, closed=True)
    gm.wale(s[0], top[0])
    gm.wale(s[1], top[0])
    for j in range(2, 8):
        gm.wale(r[j], top[j - 1])
    g = gm.graph()
    assert check_knitgraph(g).dead_ends == [s[2]]


def test_stuck_decrease_shifts_along_its_row_to_the_free_slot():
    # B1 = {A2, A3}, B2 = {A5, A6}, B3 = {A7}: A4 is stuck, the only free slot is B3's
    g, _, a, b = _three_rows([(0, 0), (1, 0), (2, 1), (3, 1), (5, 2), (6, 2), (7, 3)], 4)
    assert join_wale_end(g, a[4], True) == -1
    rows_before = _rows_of(g)
    wales_before = len(g.wale_edges())
    right, left = shift_plan(g, a[4], 1), shift_plan(g, a[4], -1)
    assert len(right) < len(left)  # round the closed row the long way also reaches B3
    lines = _repair(g)
    assert lines == [f"dead end at node {a[4]}: decrease moved 2 stitch(es) along its row "
                     "(the wales between lean by one stitch)"]
    rep = check_knitgraph(g)
    assert rep.ok, rep.lines()
    assert _rows_of(g) == rows_before  # no node left its row
    assert len(g.wale_edges()) == wales_before + 1
    # the staircase: A4, A5 -> B2 and A6, A7 -> B3; B1 keeps A2, A3
    assert sorted(g.col_in[b[2]].tolist()) == sorted([a[4], a[5]])
    assert sorted(g.col_in[b[3]].tolist()) == sorted([a[6], a[7]])
    assert sorted(g.col_in[b[1]].tolist()) == sorted([a[2], a[3]])
    _no_crossing(g, a)


def test_a_decrease_over_the_dead_end_takes_it_in():
    # B1 decreases A2 and A4 over the dead end A3 (the bunny's ear tip)
    g, _, a, b = _three_rows([(0, 0), (1, 0), (2, 1), (4, 1), (5, 2), (6, 2), (7, 3)], 4)
    _repair(g)
    rep = check_knitgraph(g)
    assert rep.ok, rep.lines()
    assert sorted(g.col_in[b[1]].tolist()) in (sorted([a[2], a[3]]), sorted([a[3], a[4]]))
    _no_crossing(g, a)


def test_saturated_row_above_moves_the_decrease_down_a_row():
    # 9 nodes of A into 4 of B (a cap's last rows): 8 links fill B, A8 has nowhere to go
    gm = GraphMaker()
    c = gm.row(9, 0.0, closed=True)
    a = gm.row(9, 1.0, closed=True)
    b = gm.row(4, 2.0, closed=True, width=9)
    for u, v in zip(c, a, strict=True):
        gm.wale(u, v)
    for i in range(8):
        gm.wale(a[i], b[i // 2])
    g = gm.graph()
    assert check_knitgraph(g).dead_ends == [a[8]]
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"at node {u}")
    assert fix.lowered == 1 and fix.dropped == [a[8]] and fix.left == []
    keep = np.ones(g.n, dtype=bool)
    keep[fix.dropped] = False
    h = compact_graph(g, keep)
    order_slots(h)
    rep = check_knitgraph(h)
    assert rep.ok and rep.dead_ends == [], rep.lines()
    assert sorted(len(r) for r in h.rows()) == [4, 8, 9]  # A has the stitch fewer
    assert rep.decreases == 5  # C8 decreases into A0 or A7 now
    assert "moved down 1 row(s)" in fix.lines[0]


def test_a_cast_on_dead_end_is_taken_out_of_its_row():
    # A8 has no parent and no child under a full row B: it holds nothing, so it goes
    gm = GraphMaker()
    a = gm.row(9, 1.0, closed=True)
    b = gm.row(4, 2.0, closed=True, width=9)
    for i in range(8):
        gm.wale(a[i], b[i // 2])
    g = gm.graph()
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"at node {u}")
    assert fix.merged == 1 and fix.dropped == [a[8]] and fix.left == []
    assert g.row_out[a[7]] == a[0] and g.row_in[a[8]] == NONE  # its neighbours join
    keep = np.ones(g.n, dtype=bool)
    keep[fix.dropped] = False
    h = compact_graph(g, keep)
    assert check_knitgraph(h).ok


def test_a_saturated_tip_closes_one_row_lower():
    # C (14) -> A (7, every node a decrease) -> B (3, the tip's last row, every node a
    # decrease too): A6 has no room above and its parents none in A; B goes, A closes the tip
    gm = GraphMaker()
    c = gm.row(14, 0.0, closed=True)
    a = gm.row(7, 1.0, closed=True)
    b = gm.row(3, 2.0, closed=True, width=7)
    for i in range(14):
        gm.wale(c[i], a[i // 2])
    for i in range(6):
        gm.wale(a[i], b[i // 2])
    g = gm.graph()
    assert check_knitgraph(g).dead_ends == [a[6]]
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"at node {u}")
    assert fix.tips == 1 and sorted(fix.dropped) == sorted(b) and fix.left == []
    assert "closes the tip" in fix.lines[0]
    keep = np.ones(g.n, dtype=bool)
    keep[fix.dropped] = False
    h = compact_graph(g, keep)
    order_slots(h)
    rep = check_knitgraph(h)
    assert rep.ok and sorted(len(r) for r in h.rows()) == [7, 14], rep.lines()


def test_a_dead_end_no_repair_reaches_is_left_and_refused(monkeypatch):
    import planner.trace.reroute as reroute

    monkeypatch.setattr(reroute, "LOWER_ROWS", 0)  # a stand-in: no room below either
    # every node of B a decrease and B not a top row: no shift, no tip to close
    g, _, a, _ = _saturated_with_row_above()
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"at node {u}")
    assert fix.left == [a[8]] and fix.dropped == []
    assert "knit check refuses the graph" in fix.lines[0]
    assert check_knitgraph(g).dead_ends == [a[8]]


def _saturated_with_row_above():
    gm = GraphMaker()
    c = gm.row(9, 0.0, closed=True)
    a = gm.row(9, 1.0, closed=True)
    b = gm.row(4, 2.0, closed=True, width=9)
    d = gm.row(4, 3.0, closed=True, width=9)
    for u, v in zip(c, a, strict=True):
        gm.wale(u, v)
    for i in range(8):
        gm.wale(a[i], b[i // 2])
    gm.connect(b, d)
    return gm.graph(), c, a, b


def _no_crossing(g: KnitGraph, a: list[int]) -> None:
    """Along row A, the children's places along row B never go back (no crossed wales)."""
    order = {v: i for r in g.rows() for i, v in enumerate(r)}
    places = [order[int(c)] for u in a for c in sorted(g.col_out[u].tolist(),
                                                         key=lambda x: order.get(x, -1))
              if c != NONE]
    assert places == sorted(places), places


def test_traced_cap_has_no_dead_ends():
    """The BFF hemisphere planned with S2 to its pole: wales converge at the tip, where the
    tracer used to leave dead ends (8 on the current main); the repair leaves none and says
    what it moved."""
    from benchmarks.knitgraph import model_ends
    from planner.guidance import guidance_forms
    from planner.mesh.load import load_mesh
    from planner.s2 import plan_s2
    from planner.timefunction import harmonic_time

    mesh = load_mesh(MESHES / "hemisphere-bff.obj")
    start, end, vtx = model_ends(mesh, "vertex")
    h = harmonic_time(mesh, start, end, vtx)
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    p = float(np.median(lengths))
    res = plan_s2(mesh, oc, ow, None, p, p, time=h)
    rep = check_knitgraph(res.trace.graph, res.trace.row_ends)
    assert rep.ok and rep.dead_ends == [], rep.lines()
    moved = [w for w in res.trace.warnings if w.startswith("dead end")]
    assert moved and all("moved" in w for w in moved), res.trace.warnings


@pytest.fixture
def dead_end_file(tmp_path):
    g, _, a, _ = _three_rows([(0, 0), (1, 0), (2, 1), (4, 1), (5, 2), (6, 2), (7, 3)], 4)
    path = tmp_path / "dead.txt"
    write_knitgraph(g, path)
    return path, a[3]


def test_check_command_exits_3_naming_the_dead_end(dead_end_file):
    path, node = dead_end_file
    out = subprocess.run([sys.executable, "-m", "station.cli", "check", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 3, out.stdout + out.stderr
    assert "NOT knittable" in out.stdout
    assert f"node {node} (row " in out.stdout and "dead ends: 1 node(s)" in out.stdout


def test_plan_refuses_dead_ends_the_repair_cannot_mend(tmp_path, monkeypatch, capsys):
    """With the repair given no reach (a stand-in for a case it cannot mend), the cap's dead
    ends reach the knit check: ``plan`` exits 3 naming them, and schedules nothing."""
    import planner.trace.reroute as reroute
    from station.cli import main

    monkeypatch.setattr(reroute, "SHIFT_REACH", 0)
    monkeypatch.setattr(reroute, "LOWER_ROWS", 0)
    monkeypatch.setattr(reroute, "_tip_rows", lambda g, u: [])
    out = tmp_path / "cap"
    code = main(["plan", str(MESHES / "hemisphere-bff.obj"), "--start", "0", "--end-tips",
                 "--course-height", "0.03", "--wale-width", "0.03", "--strategy", "s2",
                 "--no-render", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 3, err
    assert "dead ends:" in err and "could not move these decreases" in err, err
    assert not (out / "program.k").exists()
