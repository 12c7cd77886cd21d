"""A wale starting just below a one-stitch row: the lone node is dropped and the wale's next
node gets the increase fix-up (``tracer._trim_lone``).

Analytic forms on a jittered tube, as in ``test_trace_fingerprint``: the course form dz with a
close ±1 pair of course singular faces (a short course arc about 0.2 long, crossed by one wale
only) and the wale form the angle differential with a ±1 pair whose lower centre lies just
below that arc, so the extra wale it starts crosses the arc (a node with no row links and no
wale parent) and then a full row.
"""

from __future__ import annotations

import numpy as np
import pytest

import planner.trace.tracer as tracer
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace import trace_knitgraph
from tests.test_trace_fingerprint import P_C, P_W, analytic_tube, with_pair


@pytest.fixture(scope="module")
def case():
    mesh, dz, dangle, face_at = analytic_tube()
    sc = with_pair(mesh, dz, P_C, face_at(1.02, -2.1), face_at(1.02, -1.9))
    sw = with_pair(mesh, dangle, P_W, face_at(1.6, -2.0), face_at(0.93, -2.0))
    return mesh, sc, sw, mesh.vertices[:, 2]


def _lone(g: KnitGraph) -> np.ndarray:
    return np.flatnonzero((g.row_in == NONE) & (g.row_out == NONE) & (g.col_in == NONE).all(1))


def test_untrimmed_trace_has_a_lone_node_below_a_full_row(case, monkeypatch):
    # before: the tracer without the trim (what it traced until this change)
    monkeypatch.setattr(tracer, "_trim_lone", lambda g, ends: (ends, []))
    mesh, sc, sw, time = case
    tr = trace_knitgraph(mesh, sc, sw, P_C, P_W, time=time)
    g = tr.graph
    rep = check_knitgraph(g, tr.row_ends)
    assert (g.n, rep.rows, rep.closed_rows, rep.open_rows, tr.increases) == (352, 13, 12, 1, 0)
    (lone,) = _lone(g)
    child = int(g.col_out[lone, 0])
    assert g.col_out[lone, 1] == NONE and tr.node_faces[lone] in tr.course_singular
    assert len(g.rows()[g.row_of()[child]]) == 30  # a closed row, one row spacing higher
    assert 0 < g.positions[child, 2] - g.positions[lone, 2] < 0.5 * P_C  # "just below"


def test_trace_drops_the_lone_node_and_increases_into_its_child(case):
    mesh, sc, sw, time = case
    tr = trace_knitgraph(mesh, sc, sw, P_C, P_W, time=time)
    g = tr.graph
    rep = check_knitgraph(g, tr.row_ends)
    assert rep.ok and tr.warnings == []
    assert (g.n, rep.rows, rep.closed_rows, rep.open_rows, tr.increases) == (351, 12, 12, 0, 1)
    assert len(_lone(g)) == 0
    assert len(tr.node_faces) == len(tr.course_arc) == len(tr.node_wale_line) == g.n
    # the former child: now the wale's first node, fed by an increase from its row neighbour
    # (the parent of one of its row neighbours, whose other child is that neighbour)
    inc = np.flatnonzero((g.col_out != NONE).all(axis=1))
    assert len(inc) == 1
    kids = g.col_out[inc[0]].tolist()
    assert g.row_out[kids[0]] == kids[1] or g.row_out[kids[1]] == kids[0]
    assert all(g.col_in[k, 1] == NONE for k in kids)
