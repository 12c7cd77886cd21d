"""Relaxed knit-graph embedding (``planner.trace.relax``): nodes slide along their course rows
only; the share of edges within 10 % never falls (hemisphere band at P = the median edge, the
curved cylinder at half of it: both fell before the acceptance), even spacing rises, topology,
row order, surface and level sets are kept; course lengths along the surface; pipeline."""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass, replace

import numpy as np
import pytest
from material import MESHES

from planner.dec import d0
from planner.guidance import guidance_forms
from planner.knitgraph import read_knitgraph
from planner.knitgraph.stats import edge_stats
from planner.mesh.generate import cylinder
from planner.mesh.load import load_mesh
from planner.pipeline import PlanParams, plan_mesh
from planner.s2 import plan_s2
from planner.timefunction import harmonic_time
from planner.trace import trace_knitgraph
from planner.trace.relax import RelaxError, relax_rows
from planner.trace.texture import lifted_values
from station.cli import main


def _cactus_ends(mesh):
    """Trunk bottom (lowest loop along the longest axis) starts, the two arm tips end."""
    ax = int(np.argmax(np.ptp(mesh.vertices, axis=0)))
    order = sorted(mesh.loops, key=lambda lp: lp.centroid[ax])
    return order[0].id, tuple(lp.id for lp in order[1:])


@pytest.fixture(scope="module")
def cactus(tmp_path_factory):
    """The cactus planned with S2 at P = its median edge length (increases and decreases)."""
    path = MESHES / "misc-cactus.obj"
    mesh = load_mesh(path)
    start, ends = _cactus_ends(mesh)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = float(np.median(lengths))
    params = PlanParams(start=(start,), end=ends, course_height=P, wale_width=P,
                        strategy="s2", render=False)
    out = tmp_path_factory.mktemp("relax")
    res = plan_mesh(mesh, params, out / "relaxed")
    return path, mesh, P, params, out, res


@dataclass
class Case:
    mesh: object
    P: float
    trace: object
    relaxed: object


def _s2_case(name: str, factor: float) -> Case:
    """S2 on a generated tube from its longer loop to the other (as benchmarks/knitgraph)."""
    mesh = load_mesh(MESHES / name)
    loops = sorted(mesh.loops, key=lambda lp: -lp.length)
    h = harmonic_time(mesh, [loops[0].id], [lp.id for lp in loops[1:]])
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths))
    tr = plan_s2(mesh, oc, ow, None, P, P, time=h).trace
    return Case(mesh, P, tr, relax_rows(mesh, tr, P, P))


@pytest.fixture(scope="module")
def band():
    """Hemisphere band at P = its median edge: rows with wrong stitch counts (a closed row of
    4.9 P with 2 nodes); the unaccepted relaxation lowered the share 75.7 → 70.7 %."""
    return _s2_case("hemisphere-7x32.obj", 1.0)


@pytest.fixture(scope="module")
def tube():
    """Curved 6-sided cylinder at half its median edge: chords cut the facet corners; the
    unaccepted relaxation lowered the share 61.2 → 58.7 %."""
    return _s2_case("curved-cylinder-9x6.obj", 0.5)


@pytest.fixture(params=["cactus", "band", "tube"])
def case(request) -> Case:
    if request.param == "cactus":
        _, mesh, P, _, _, res = request.getfixturevalue("cactus")
        return Case(mesh, P, res.trace, res.relaxed)
    return request.getfixturevalue(request.param)


def _scored_within(graph, positions, course_surface, P) -> int:
    """Edges within 10 % as the acceptance scores them: course edges along their row, wale
    edges by 3-D chords."""
    we = graph.wale_edges()
    wale = np.linalg.norm(positions[we[:, 1]] - positions[we[:, 0]], axis=1)
    return int(np.sum(np.abs(course_surface / P - 1) <= 0.1)
               + np.sum(np.abs(wale / P - 1) <= 0.1))


@pytest.mark.parametrize("which, gain", [("band", 0.01), ("tube", 0.0)])
def test_relax_never_lowers_the_share_within_10pct(request, which, gain):
    """On the tube the course edges are all within 10 % along the surface already and a row
    slide cannot fix a wale edge, so there only the guarantee is asserted."""
    c = request.getfixturevalue(which)
    tr, P = c.trace, c.P
    g = tr.graph
    raw = _scored_within(g, g.positions, tr.surface_lengths()[0], P)
    n_edges = len(g.course_edges()) + len(g.wale_edges())
    assert raw / n_edges < 0.95  # a case with room to gain (measured 0.762 and 0.889)
    variants = [c.relaxed] + [relax_rows(c.mesh, tr, P, P, **kw) for kw in
                              ({"nodes": False}, {"wale_weights": (0.3,), "steps": 1},
                               {"wale_weights": (0.0,)}, {"max_slide": 0.05})]
    for rel in variants:  # counts, not shares: the guarantee is exact
        assert _scored_within(g, rel.positions, rel.course_surface, P) >= raw
    assert variants[-1].max_slide <= 0.05 + 1e-12 and c.relaxed.max_slide <= 1.0 + 1e-12
    best = _scored_within(g, c.relaxed.positions, c.relaxed.course_surface, P)
    assert best >= raw + gain * n_edges  # measured +4.6 points on the band
    rows_only = _scored_within(g, variants[1].positions, variants[1].course_surface, P)
    assert best >= rows_only  # the node stage starts from the row stage


def test_relax_does_not_chase_chords_on_a_faceted_tube(tube):
    """Scoring course edges along the surface, the node stage has no reason to park nodes on
    the 6-sided tube's corners to lengthen chords (it did when it scored chords: course chords
    52 → 91 % while the surface share stayed 100 %)."""
    tr, rel, P = tube.trace, tube.relaxed, tube.P
    raw = edge_stats(tr.graph, P, P)
    after = edge_stats(rel.graph(tr.graph), P, P)
    assert after.course.within <= raw.course.within + 0.1
    # along the surface every course edge was within 10 % as traced; the node stage's nudges
    # may trade one for a wale edge (the count of both rises), never for nothing
    srf = np.abs(rel.course_surface / P - 1) <= 0.1
    wale_gain = (after.wale.within - raw.wale.within) * after.wale.count
    assert srf.sum() + wale_gain >= len(srf) + 1 or srf.all()
    assert srf.mean() >= 0.99  # measured 1 edge of 144


def test_unmoved_nodes_keep_their_traced_positions(tube, band):
    tr, rel = tube.trace, tube.relaxed
    still = rel.slide == 0.0
    assert still.any()  # measured: 28 of 148 nodes keep their traced candidate
    assert np.array_equal(rel.positions[still], tr.graph.positions[still])
    assert np.array_equal(rel.node_faces[still], tr.node_faces[still])
    assert np.array_equal(rel.course_arc[still], tr.course_arc[still])
    pinned = relax_rows(band.mesh, band.trace, band.P, band.P, anchor_weight=1e6, nudges=())
    assert pinned.max_slide < 1e-3  # relaxations pinned to the trace move (almost) nothing


def test_course_lengths_along_the_surface(case):
    tr, rel, P = case.trace, case.relaxed, case.P
    g = tr.graph
    ce = g.course_edges()
    assert rel.course_surface.shape == (len(ce),)
    chord = np.linalg.norm(rel.positions[ce[:, 1]] - rel.positions[ce[:, 0]], axis=1)
    assert np.all(rel.course_surface >= chord - 1e-9 * P)  # an arc is never shorter than a chord
    line, L = tr.node_course_line, tr.course_line_lengths
    for row in g.rows():  # a closed row's edges add up to its polyline's length
        if g.row_in[row[0]] != -1 and len(row) > 1:
            e = np.isin(ce[:, 0], row)
            assert rel.course_surface[e].sum() == pytest.approx(L[line[row[0]]], rel=1e-9)
    traced = tr.surface_lengths()[0]
    share = float(np.mean(np.abs(traced / P - 1.0) <= 0.1))
    assert rel.surface["course_within_10pct_level_set"] == pytest.approx(share, abs=1e-12)
    mine = float(np.mean(np.abs(rel.course_surface / P - 1.0) <= 0.1))
    assert rel.surface["course_within_10pct"] == pytest.approx(mine, abs=1e-12)


def test_plain_cylinder_relax_is_nearly_a_no_op():
    mesh = cylinder(rings=20, around=30, radius=1.0, height=2.0, jitter=0.3, seed=2)
    pc, pw, height = 0.31, 0.27, 2.0
    k = round(height / pc - 0.5)
    sigma_c = d0(mesh) @ (mesh.vertices[:, 2] * pc * (k + 0.5) / height)
    theta = np.arctan2(mesh.vertices[:, 1], mesh.vertices[:, 0])
    i, j = mesh.edges.T
    m = round(2 * np.pi / pw)
    sigma_w = -(m * pw / (2 * np.pi)) * np.angle(np.exp(1j * (theta[j] - theta[i])))
    tr = trace_knitgraph(mesh, sigma_c, sigma_w, pc, pw, time=mesh.vertices[:, 2])
    rel = relax_rows(mesh, tr, pc, pw)
    assert tr.increases == tr.decreases == 0 and tr.graph.n > 100
    assert rel.max_slide < 0.05  # every node stays within 5 % of a stitch of its level-set place
    assert rel.rows_limited == 0
    before, after = edge_stats(tr.graph, pc, pw), edge_stats(rel.graph(tr.graph), pc, pw)
    assert after.course.within >= before.course.within == 1.0
    assert after.wale.within == before.wale.within == 1.0


def test_relax_evens_the_rows_of_a_shaped_mesh(cactus):
    _, mesh, P, _, _, res = cactus
    tr, rel = res.trace, res.relaxed
    assert tr.increases + tr.decreases > 0
    before = edge_stats(tr.graph, P, P)
    after = edge_stats(rel.graph(tr.graph), P, P)
    assert after.course.within >= before.course.within + 0.05  # measured 0.88 → 0.97
    assert after.within > before.within
    assert 0 < rel.max_slide < 1.0 and rel.mean_slide < 0.2


def test_relax_keeps_topology_and_returns_copies(case):
    g, rel = case.trace.graph, case.relaxed
    rg = rel.graph(g)
    for name in ("row_in", "row_out", "col_in", "col_out"):
        assert np.array_equal(getattr(g, name), getattr(rg, name)), name
        assert getattr(g, name) is not getattr(rg, name)
    assert not np.allclose(g.positions, rg.positions)
    assert np.array_equal(rg.positions, rel.positions)


def test_relaxed_nodes_stay_on_the_surface_and_on_their_row_level_set(case):
    mesh, P, tr, rel = case.mesh, case.P, case.trace, case.relaxed
    b, f = rel.node_bary, rel.node_faces
    assert b.min() >= -1e-9 and np.allclose(b.sum(axis=1), 1.0, atol=1e-12)
    x = mesh.vertices[mesh.faces[f]]
    assert np.allclose(np.einsum("ni,nij->nj", b, x), rel.positions, atol=1e-9 * P, rtol=0)
    # on the course level set: in regular faces α is linear, so Σ b_m α_m ≡ level (mod P)
    tex = tr.course
    regular = tex.face_k[f] == 0
    assert regular.mean() > 0.9
    alpha = np.einsum("ni,ni->n", b[regular], lifted_values(tex, mesh)[f[regular], :3])
    phase = np.mod(alpha - tex.level + 0.5 * tex.period, tex.period) - 0.5 * tex.period
    assert np.abs(phase).max() < 1e-9 * tex.period


def test_order_along_every_row_and_open_row_ends_are_kept(case):
    tr, rel = case.trace, case.relaxed
    g = tr.graph
    line, L = tr.node_course_line, tr.course_line_lengths
    for row in g.rows():
        row = np.array(row)
        s = rel.course_arc[row]
        closed = g.row_in[row[0]] != -1
        assert bool(tr.course_line_closed[line[row[0]]]) == closed
        steps = np.diff(s)
        if closed:  # one wrap round the loop, every other step forward
            steps = np.append(steps, s[0] - s[-1])
            assert np.sum(steps < 0) <= 1 and np.all(np.mod(steps, L[line[row[0]]]) > 0)
        else:
            assert np.all(steps > 0)
            assert s[0] >= 0 and s[-1] <= L[line[row[0]]]


def test_closed_rows_end_more_evenly_spaced(cactus):
    _, _, P, _, _, res = cactus
    tr, rel = res.trace, res.relaxed
    spread = {"raw": [], "relaxed": []}
    for row in tr.graph.rows():
        if tr.graph.row_in[row[0]] == -1 or len(row) < 3:
            continue
        Lr = tr.course_line_lengths[tr.node_course_line[row[0]]]
        for key, arc in (("raw", tr.course_arc), ("relaxed", rel.course_arc)):
            s = arc[row]
            gaps = np.mod(np.append(np.diff(s), s[0] - s[-1]), Lr)
            assert gaps.sum() == pytest.approx(Lr)  # a closed row keeps its length
            spread[key].append(gaps.std() / P)
    assert np.mean(spread["relaxed"]) < 0.5 * np.mean(spread["raw"])


def test_relax_refuses_bad_input(cactus):
    _, mesh, P, _, _, res = cactus
    tr = res.trace
    with pytest.raises(RelaxError, match="period_w"):
        relax_rows(mesh, tr, P, 0.0)
    with pytest.raises(RelaxError, match="anchor_weight"):
        relax_rows(mesh, tr, P, P, anchor_weight=0.0)  # the anchor keeps the solve posed
    with pytest.raises(RelaxError, match="iterations"):
        relax_rows(mesh, tr, P, P, iterations=0)
    with pytest.raises(RelaxError, match="max_slide"):
        relax_rows(mesh, tr, P, P, max_slide=float("nan"))
    with pytest.raises(RelaxError, match="steps"):
        relax_rows(mesh, tr, P, P, steps=0)
    with pytest.raises(RelaxError, match="wale_weights"):
        relax_rows(mesh, tr, P, P, wale_weights=())
    with pytest.raises(RelaxError, match="wale_weights"):
        relax_rows(mesh, tr, P, P, wale_weights=(0.3, -1.0))
    with pytest.raises(RelaxError, match="course arc"):
        relax_rows(mesh, replace(tr, course_arc=None), P, P)
    arc = tr.course_arc.copy()
    arc[7] += 0.3 * P  # a node that is not where its arc says
    with pytest.raises(RelaxError, match="node 7 lies"):
        relax_rows(mesh, replace(tr, course_arc=arc), P, P)


def test_report_carries_both_stats_and_no_relax_writes_the_level_set(cactus):
    path, _, P, params, out, res = cactus
    rep = json.loads((out / "relaxed" / "report.json").read_text())
    ex = rep["extra"]
    assert ex["relax"]["enabled"] is True and ex["relax"]["max_slide_P"] > 0
    srf = ex["relax"]["surface"]
    assert srf["course_within_10pct"] > srf["course_within_10pct_level_set"] > 0.5
    assert ex["edge_stats"]["within_10pct"] >= ex["edge_stats_level_set"]["within_10pct"]
    for key in ("edge_stats", "edge_stats_level_set"):
        for kind in ("course", "wale"):
            st = ex[key][kind]
            assert sum(st["histogram"]) == st["count"] > 0 and len(st["bins"]) > 2
    assert ex["edge_stats"]["course"]["within_10pct"] > \
        ex["edge_stats_level_set"]["course"]["within_10pct"]
    written = read_knitgraph(out / "relaxed" / "knitgraph.txt")
    assert np.allclose(written.positions, res.relaxed.positions, atol=1e-6 * P, rtol=1e-8)
    argv = ["plan", str(path), "--start", str(params.start[0]), "--end",
            ",".join(map(str, params.end)), "--course-height", repr(P), "--wale-width",
            repr(P), "--strategy", "s2", "--no-render", "--no-relax", "--out",
            str(out / "raw")]
    with contextlib.redirect_stderr(io.StringIO()):
        assert main(argv) == 0
    raw = json.loads((out / "raw" / "report.json").read_text())["extra"]
    assert raw["relax"] == {"enabled": False}
    assert raw["edge_stats"] == raw["edge_stats_level_set"] == ex["edge_stats_level_set"]
    graph = read_knitgraph(out / "raw" / "knitgraph.txt")
    assert np.allclose(graph.positions, res.trace.graph.positions, atol=1e-6 * P, rtol=1e-8)
