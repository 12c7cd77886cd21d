"""The traced graph of fixed analytic forms, pinned; the array forms of the tracer's internals
agree with their list forms.

The forms need no solver (so no solver version can move them): on a jittered tube the course
form is dz and the wale form the angle differential, each with one ±1 pair of singular faces
made by adding one period along a dual path between them, so the trace has a short row, an
increase and a decrease.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from planner.knitgraph.check import check_knitgraph
from planner.mesh.generate import cylinder
from planner.mesh.record import Mesh
from planner.trace import trace_knitgraph, wale_levels
from planner.trace.arclength import node_arcs
from planner.trace.curves import PieceArrays, edge_crossings, face_pieces, piece_arrays
from planner.trace.polylines import chain_ends, chain_flat, chain_pieces, flat_parts
from planner.trace.texture import integrate

P_C, P_W = 0.17, 2 * np.pi / 29


def _dual_path(mesh: Mesh, a: int, b: int) -> list[tuple[int, int]]:
    """(face, edge crossed) steps of a shortest face-to-face path from a to b."""
    prev: dict[int, tuple[int, int] | None] = {a: None}
    front = [a]
    while b not in prev:
        nxt = []
        for f in front:
            for e in mesh.face_edges[f].tolist():
                for g in mesh.edge_faces[e].tolist():
                    if g >= 0 and g not in prev:
                        prev[g] = (f, e)
                        nxt.append(g)
        front = nxt
    steps = []
    f = b
    while (step := prev[f]) is not None:
        steps.append(step)
        f = step[0]
    return steps[::-1]


def with_pair(mesh: Mesh, sigma: np.ndarray, P: float, a: int, b: int) -> np.ndarray:
    """σ plus one period across every edge of a dual path: k = +1 at face a, −1 at face b."""
    s = sigma.copy()
    for f, e in _dual_path(mesh, a, b):
        m = int(np.flatnonzero(mesh.face_edges[f] == e)[0])
        s[e] += P * mesh.face_signs[f, m]
    return s


def analytic_tube():
    """(mesh, dz form, angle form, face_at(z, angle)): the jittered tube and exact forms the
    analytic trace tests put their singular pairs on."""
    mesh = cylinder(rings=16, around=24, radius=1.0, height=2.0, jitter=0.3, seed=2)
    v = mesh.vertices
    i, j = mesh.edges.T
    theta = np.arctan2(v[:, 1], v[:, 0])
    c = v[mesh.faces].mean(axis=1)
    ca = np.arctan2(c[:, 1], c[:, 0])

    def face_at(z: float, a: float) -> int:
        return int(np.argmin((c[:, 2] - z) ** 2 + np.angle(np.exp(1j * (ca - a))) ** 2))

    return mesh, v[j, 2] - v[i, 2], np.angle(np.exp(1j * (theta[j] - theta[i]))), face_at


@pytest.fixture(scope="module")
def case():
    mesh, dz, dangle, face_at = analytic_tube()
    sc = with_pair(mesh, dz, P_C, face_at(1.0, 0.3), face_at(1.0, 2.5))
    sw = with_pair(mesh, dangle, P_W, face_at(0.6, -2.0), face_at(1.5, -2.0))
    return mesh, sc, sw, mesh.vertices[:, 2]


def test_traced_graph_matches_its_fingerprint(case):
    # Pinned on the tracer as it was before its vectorisation (commit 6204414) and unchanged
    # by it. A deliberate change of what the tracer produces updates these figures, saying why.
    mesh, sc, sw, time = case
    tr = trace_knitgraph(mesh, sc, sw, P_C, P_W, time=time)
    rep = check_knitgraph(tr.graph, tr.row_ends)
    g = tr.graph
    assert (g.n, rep.rows, rep.closed_rows, rep.open_rows) == (353, 13, 12, 1)
    assert (tr.increases, tr.decreases, len(tr.course_singular), len(tr.wale_singular)) == \
        (1, 1, 2, 2)
    assert rep.ok and tr.warnings == []
    links = np.concatenate([g.row_in, g.row_out, g.col_in.ravel(), g.col_out.ravel()])
    assert hashlib.sha256(links.astype("<i8").tobytes()).hexdigest()[:16] == "cac097822116c1b8"
    assert float(g.positions.sum()) == pytest.approx(360.020229941, abs=1e-8)
    assert float(tr.course_arc.sum()) == pytest.approx(1067.031814392, abs=1e-8)


def test_wale_levels_without_their_arrays_trace_the_same(case):
    mesh, sc, sw, time = case
    levels = wale_levels(mesh, sw, P_W, time)
    with_arrays = trace_knitgraph(mesh, sc, sw, P_C, P_W, time=time, wale=levels)
    levels.piece_arrays = None  # rebuilt from ``pieces``
    without = trace_knitgraph(mesh, sc, sw, P_C, P_W, time=time, wale=levels)
    for name in ("positions", "row_in", "row_out", "col_in", "col_out"):
        assert np.array_equal(getattr(with_arrays.graph, name), getattr(without.graph, name))


def test_array_forms_agree_with_the_list_forms(case):
    mesh, sc, sw, time = case
    for sigma, P in ((sc, P_C), (sw, P_W)):
        tex = integrate(mesh, sigma, P, P / 4)
        cross = edge_crossings(mesh, tex)
        assert dict(cross.lookup) == {(int(e), int(n)): x for x, (e, n)
                                      in enumerate(zip(cross.edge, cross.level, strict=True))}
        assert cross.lookup.get((0, 10 ** 6)) is None
        arrays = piece_arrays(mesh, tex, cross)
        pieces = face_pieces(mesh, tex, cross)
        back = PieceArrays.from_list(pieces)
        for name in ("face", "ends", "start", "bary"):
            assert np.array_equal(getattr(arrays, name), getattr(back, name))
        assert any(len(p.bary) > 2 for p in pieces)  # the singular faces are in
        lines = chain_pieces(pieces, len(cross.t))
        assert [(pl.parts, pl.closed, pl.start_face, pl.end_face) for pl in lines] == \
            [(pl.parts, pl.closed, pl.start_face, pl.end_face)
             for pl in chain_ends(arrays.face, arrays.ends, len(cross.t))]
        walked, flat = chain_flat(arrays.face, arrays.ends, len(cross.t))
        _same_flat(flat, flat_parts(walked))
        flip = np.arange(len(walked)) % 2 == 0
        for li in np.flatnonzero(flip):
            walked[li].reverse()
        _same_flat(flat.reversed(flip), flat_parts(walked))
        poly = np.repeat(np.arange(len(walked)), 2)
        par = np.tile([0.25, 0.75], len(walked)) * flat.counts[poly]
        a_list, t_list = node_arcs(mesh, pieces, walked, poly, par)
        a_arr, t_arr = node_arcs(mesh, arrays, walked, poly, par)
        assert np.array_equal(a_list, a_arr) and np.array_equal(t_list, t_arr)
        assert np.all(np.diff(a_arr.reshape(-1, 2), axis=1) > 0)  # later along, longer arc


def _same_flat(a, b) -> None:
    for name in ("line", "piece", "rev", "k", "counts"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
