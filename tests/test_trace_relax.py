"""Relaxed knit-graph embedding (``planner.trace.relax``): nodes slide along their course rows
only; even spacing rises, topology, row order, surface and level sets are kept; pipeline."""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import replace

import numpy as np
import pytest

from planner.dec import d0
from planner.knitgraph import read_knitgraph
from planner.knitgraph.stats import edge_stats
from planner.mesh.generate import cylinder
from planner.mesh.load import load_mesh
from planner.pipeline import PlanParams, plan_mesh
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
def cactus(shared, tmp_path_factory):
    """The cactus planned with S2 at P = its median edge length (increases and decreases)."""
    path = shared / "meshes" / "misc-cactus.obj"
    mesh = load_mesh(path)
    start, ends = _cactus_ends(mesh)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = float(np.median(lengths))
    params = PlanParams(start=(start,), end=ends, course_height=P, wale_width=P,
                        strategy="s2", render=False)
    out = tmp_path_factory.mktemp("relax")
    res = plan_mesh(mesh, params, out / "relaxed")
    return path, mesh, P, params, out, res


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


def test_relax_keeps_topology_and_returns_copies(cactus):
    _, _, _, _, _, res = cactus
    g, rg = res.trace.graph, res.graph
    for name in ("row_in", "row_out", "col_in", "col_out"):
        assert np.array_equal(getattr(g, name), getattr(rg, name)), name
        assert getattr(g, name) is not getattr(rg, name)
    assert not np.allclose(g.positions, rg.positions)
    assert np.array_equal(rg.positions, res.relaxed.positions)


def test_relaxed_nodes_stay_on_the_surface_and_on_their_row_level_set(cactus):
    _, mesh, P, _, _, res = cactus
    tr, rel = res.trace, res.relaxed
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


def test_order_along_every_row_and_open_row_ends_are_kept(cactus):
    _, _, _, _, _, res = cactus
    tr, rel = res.trace, res.relaxed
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
