"""S2: Knöppel start, automatic helix elimination, lower bound, short rows where they belong."""

from __future__ import annotations

import numpy as np
import pytest
from material import MESHES

from planner.constraints import ConstraintSet, FaceIndex
from planner.guidance import guidance_forms
from planner.knitgraph.check import check_knitgraph
from planner.mesh.generate import curved_cylinder, cylinder
from planner.s2 import S2Error, plan_s2
from planner.s2.cycles import helix_cycle
from planner.solve import solve_s1
from planner.timefunction import harmonic_time
from planner.trace import trace_knitgraph

PC, PW = 0.23, 0.2


def fig6_tube():
    """A jittered tube with faces a (low, one side) and b (high, other side): paper Fig. 6."""
    mesh = cylinder(rings=28, around=40, radius=1, height=3, jitter=0.3, seed=1)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])
    a = int(np.argmin((c[:, 2] - 1.0) ** 2 + ang ** 2))  # +1 low on one side
    b = int(np.argmin((c[:, 2] - 2.0) ** 2 + np.angle(np.exp(1j * (ang - np.pi))) ** 2))
    return mesh, h, oc, ow, a, b


@pytest.fixture(scope="module")
def tube():
    return fig6_tube()


def test_offset_pair_forces_a_helix_and_its_cycle_removes_it(tube):
    mesh, h, oc, ow, a, b = tube
    # paper Fig. 6 left: a +1/−1 course pair about 4 periods apart in height
    s1 = solve_s1(mesh, oc, ow, ConstraintSet((FaceIndex(a, 1), FaceIndex(b, -1))), PC, PW)
    tr = trace_knitgraph(mesh, s1.course.sigma, s1.wale.sigma, PC, PW, time=h)
    rep = check_knitgraph(tr.graph, tr.row_ends)
    assert len(rep.helices) == 1
    helix = rep.helices[0]
    assert helix.birth_faces + helix.death_faces in ([a, b], [b, a])
    assert helix.nodes > 2 * 31  # the helical row winds round more than twice
    cyc = helix_cycle(mesh, h, helix.birth_faces[0], helix.death_faces[0])
    assert cyc.separates and len(cyc.loops) == 1
    # Stokes: the cycle between the pair carries one whole period while the indices are fixed
    assert abs(abs(cyc.integral(s1.course.sigma)) - PC) < 1e-9
    # paper Fig. 7: S2 from this placement adds the cycle and frees the indices
    start = np.zeros(mesh.n_faces, dtype=int)
    start[a], start[b] = 1, -1
    s2 = plan_s2(mesh, oc, ow, None, PC, PW, time=h, start_course_indices=start)
    assert s2.helices_before == 1 and s2.helices_after == 0
    assert s2.check.ok, s2.check.lines()
    assert s2.log[0].helices == 1 and s2.log[-1].helices == 0
    assert len(s2.cycles) == 1
    assert abs(s2.cycles[0].integral(s2.sigma_c)) < 1e-9
    assert s2.lower_bound <= s2.objective
    assert s2.max_residual < 1e-9


def test_s2_on_curved_cylinder_puts_short_rows_outside_the_bend():
    bend = 3.0
    mesh = curved_cylinder(rings=9, around=6, radius=1.0, bend_radius=bend)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    res = plan_s2(mesh, oc, ow, None, 0.35, 0.35, time=h)
    assert res.check.ok, res.check.lines()
    g = res.trace.graph
    rows = g.rows()
    short = [r for r in rows if g.row_out[r[-1]] != r[0]]
    assert len(short) >= 3
    # distance from the bend axis (the y-parallel line through the centre of curvature)
    p = g.positions
    dist = np.hypot(p[:, 0] - bend, p[:, 2])
    nodes_short = np.concatenate(short)
    assert np.mean(dist[nodes_short] > bend) > 0.8
    # the outside of the bend gets more rows: more nodes outside than inside overall
    assert np.sum(dist > bend) > 1.3 * np.sum(dist < bend)
    assert res.lower_bound <= res.objective
    assert res.n_integers >= 2 * mesh.n_faces


def test_s2_needs_the_time_function(tube):
    mesh, h, oc, ow, *_ = tube
    with pytest.raises(S2Error, match="time function"):
        plan_s2(mesh, oc, ow, None, PC, PW)
    with pytest.raises(S2Error, match="one integer per face"):
        plan_s2(mesh, oc, ow, None, PC, PW, time=h, start_course_indices=np.zeros(3))


def test_s2_on_a_hemisphere_band_decreases_toward_the_pole():
    from planner.mesh.load import load_mesh

    mesh = load_mesh(MESHES / "hemisphere-7x32.obj")
    equator = max(mesh.loops, key=lambda lp: lp.length)
    top = [lp.id for lp in mesh.loops if lp.id != equator.id]
    h = harmonic_time(mesh, [equator.id], top)
    oc, ow = guidance_forms(mesh, h)
    res = plan_s2(mesh, oc, ow, None, 0.11, 0.11, time=h)
    assert res.check.ok, res.check.lines()
    g = res.trace.graph
    assert res.check.decreases > 10 * max(res.check.increases, 1) // 2
    lengths = [len(r) for r in g.rows()]
    z = [float(g.positions[r, 2].mean()) for r in g.rows()]
    assert lengths[int(np.argmin(z))] > 1.5 * lengths[int(np.argmax(z))]  # rows shrink upward
    # the refinement moved the wale indices downhill from the Knöppel start
    raw = plan_s2(mesh, oc, ow, None, 0.11, 0.11, time=h, refine_rounds=0)
    assert res.wale_refine.moves > 0 and raw.wale_refine is None
    assert res.objective_w < raw.objective_w
    # with the raw Knöppel placement some wales touch a row and turn back near the wale
    # singularities: split there, still knittable
    assert raw.check.ok, raw.check.lines()
    assert any("touch a row" in w for w in raw.trace.warnings)
