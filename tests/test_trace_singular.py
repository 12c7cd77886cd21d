"""Singular faces: exact Knöppel level curves, short-row ends, increases and decreases."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import ConstraintSet, FaceIndex
from planner.guidance import guidance_forms
from planner.knitgraph.check import check_knitgraph
from planner.mesh.generate import cylinder
from planner.mesh.record import build_mesh
from planner.solve import solve_s1
from planner.timefunction import harmonic_time
from planner.trace import trace_knitgraph
from planner.trace.curves import CENTRE, edge_crossings, face_pieces
from planner.trace.texture import integrate


def knoppel_value(bary, hat, P, k):
    """Reference interpolant (planner-math §3): b·α̂ + P k Λ(b), Λ the piecewise angle."""
    bi, bj, bk = bary
    if bk <= bi and bk <= bj:
        lam = (1 + (bj - bi) / (1 - 3 * bk)) / 6
    elif bi <= bj and bi <= bk:
        lam = (3 + (bk - bj) / (1 - 3 * bi)) / 6
    else:
        lam = (5 + (bi - bk) / (1 - 3 * bj)) / 6
    return float(np.dot(bary, hat) + P * k * lam)


@pytest.mark.parametrize("seed", range(40))
def test_singular_face_curves_are_exact(seed):
    rng = np.random.default_rng(seed)
    verts = np.column_stack([rng.uniform(-1, 1, (3, 2)), np.zeros(3)])
    if np.cross(verts[1] - verts[0], verts[2] - verts[0])[2] < 0:
        verts = verts[[0, 2, 1]]
    mesh = build_mesh(verts, np.array([[0, 1, 2]]))
    P = 1.0
    k = int(rng.choice([-2, -1, 1, 2]))
    s = mesh.face_signs[0].astype(float)
    along = rng.uniform(-1.5, 1.5, 3)
    along[2] = P * k - along[0] - along[1]  # σ(0→1) + σ(1→2) + σ(2→0) = P k
    sigma = np.zeros(3)
    sigma[mesh.face_edges[0]] = s * along
    tex = integrate(mesh, sigma, P, P / 4)
    assert tex.face_k[0] == k
    cross = edge_crossings(mesh, tex)
    pieces = face_pieces(mesh, tex, cross)
    assert sum(CENTRE in p.ends for p in pieces) == abs(k)
    used = sorted(x for p in pieces for x in p.ends if x != CENTRE)
    assert used == list(range(len(cross.t)))  # every edge crossing ends exactly one curve
    A0 = tex.value[mesh.faces[0]] + P * tex.corner_lift[0, :3]
    hat = A0 - P * k * np.array([0, 1, 2]) / 3
    for p in pieces:
        for b in p.bary[1:-1]:
            val = knoppel_value(b, hat, P, k)
            off = (val - tex.level) / P
            assert abs(off - round(off)) < 1e-9


def _cylinder_case(kind, za, zb, aa, ab):
    mesh = cylinder(rings=28, around=40, radius=1, height=3, jitter=0.3, seed=1)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])

    def face_at(z, a):
        return int(np.argmin((c[:, 2] - z) ** 2 + np.angle(np.exp(1j * (ang - a))) ** 2))

    a, b = face_at(za, aa), face_at(zb, ab)
    sol = solve_s1(mesh, oc, ow, ConstraintSet((FaceIndex(a, 1, kind), FaceIndex(b, -1, kind))),
                   0.23, 0.2)
    res = trace_knitgraph(mesh, sol.course.sigma, sol.wale.sigma, 0.23, 0.2, time=h)
    return mesh, h, oc, ow, a, b, sol, res


def test_course_pair_at_one_height_makes_one_short_row():
    *_, a, b, _, res = _cylinder_case("course", 1.5, 1.5, 0.0, np.pi)
    rep = check_knitgraph(res.graph, res.row_ends)
    assert rep.ok, rep.lines()
    assert rep.closed_rows == 13 and rep.open_rows == 1
    short = [r for r, (s, e) in enumerate(res.row_ends) if s >= 0]
    assert len(short) == 1
    assert set(res.row_ends[short[0]]) == {a, b}  # the short row ends at the two singular faces
    assert sorted(res.course_singular) == sorted([a, b])


def test_wale_pair_makes_one_increase_and_one_decrease():
    *_, a, b, _, res = _cylinder_case("wale", 0.86, 2.14, 0.0, 0.0)
    rep = check_knitgraph(res.graph, res.row_ends)
    assert rep.ok, rep.lines()
    assert res.increases == 1 and res.decreases == 1
    assert rep.increases == 1 and rep.decreases == 1
    g = res.graph
    inc = int(np.nonzero((g.col_out >= 0).all(axis=1))[0][0])
    dec = int(np.nonzero((g.col_in >= 0).all(axis=1))[0][0])
    z = g.positions[:, 2]
    assert abs(z[inc] - 0.86) < 0.3 and abs(z[dec] - 2.14) < 0.3  # at the +1 and −1 faces
    lengths = sorted({len(r) for r in g.rows()})
    assert lengths == [31, 32]  # one more column between the pair


def jittered_tube_with_two_faces():
    """A jittered 20 × 30 tube, its harmonic time and guidance forms, and two faces a (low,
    +x side) and b (higher, −x side) to place a singular pair on."""
    mesh = cylinder(rings=20, around=30, radius=1, height=2, jitter=0.3, seed=4)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    a = int(np.argmin((c[:, 2] - 0.7) ** 2 + c[:, 1] ** 2 + (c[:, 0] - 1) ** 2))
    b = int(np.argmin((c[:, 2] - 1.4) ** 2 + c[:, 1] ** 2 + (c[:, 0] + 1) ** 2))
    return mesh, h, oc, ow, a, b


def test_precomputed_wale_levels_give_the_same_graph_and_must_match():
    from planner.trace import TraceError, wale_levels

    mesh, h, oc, ow, a, b = jittered_tube_with_two_faces()
    cset = ConstraintSet((FaceIndex(a, 1, "wale"), FaceIndex(b, -1, "wale")))
    s1 = solve_s1(mesh, oc, ow, cset, 0.25, 0.22)
    levels = wale_levels(mesh, s1.wale.sigma, 0.22, h)
    for _ in range(2):  # the cached polylines are not changed by a trace
        cached = trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=h,
                                 wale=levels)
        fresh = trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=h)
        for name in ("positions", "row_in", "row_out", "col_in", "col_out"):
            assert np.array_equal(getattr(cached.graph, name), getattr(fresh.graph, name))
    assert cached.increases == fresh.increases == 1 and cached.decreases == 1
    with pytest.raises(TraceError, match="another wale form"):
        trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma * 1.01, 0.25, 0.22, time=h,
                        wale=levels)


def test_a_prepared_mesh_gives_the_same_trace_and_must_match():
    from planner.trace import TraceError, wale_levels
    from planner.trace.prepared import prepare_mesh

    mesh, h, oc, ow, a, b = jittered_tube_with_two_faces()
    cset = ConstraintSet((FaceIndex(a, 1, "course"), FaceIndex(b, -1, "course"),
                          FaceIndex(b, 1, "wale"), FaceIndex(a, -1, "wale")))
    s1 = solve_s1(mesh, oc, ow, cset, 0.25, 0.22)
    prep = prepare_mesh(mesh, h)
    levels = wale_levels(mesh, s1.wale.sigma, 0.22, h, prep)
    fresh = trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=h)
    for _ in range(2):  # nothing prepared or cached is changed by a trace
        kept = trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=h,
                               wale=levels, prepared=prep)
        for name in ("positions", "row_in", "row_out", "col_in", "col_out"):
            assert np.array_equal(getattr(kept.graph, name), getattr(fresh.graph, name))
        for name in ("node_bary", "course_arc", "wale_arc", "course_line_lengths",
                     "wale_line_lengths"):
            assert np.array_equal(getattr(kept, name), getattr(fresh, name))
        assert kept.row_ends == fresh.row_ends and kept.warnings == fresh.warnings
    assert fresh.increases >= 1 and fresh.decreases >= 1 and len(fresh.course_singular) == 2
    other = cylinder(rings=20, around=30, radius=1, height=2, jitter=0.3, seed=4)
    with pytest.raises(TraceError, match="another mesh or root"):
        trace_knitgraph(other, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=h,
                        prepared=prep)
    with pytest.raises(TraceError, match="another mesh or root"):
        trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, 0.25, 0.22, time=1.0 - h,
                        prepared=prep)
