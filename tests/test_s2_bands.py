"""S2 additions: proactive band cycles, re-insertion of cancelled pairs, helix-free sock."""

from __future__ import annotations

import numpy as np
import pytest
from test_s2_helix import PC, PW, fig6_tube

from planner.constraints import ConstraintSet, FaceIndex, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import curved_cylinder
from planner.s2 import plan_s2
from planner.s2.bands import arc_height, band_cycles, unbalanced
from planner.s2.form import S2Form, with_free_faces
from planner.s2.mover import Mover
from planner.s2.restore import restore_pairs
from planner.solve import solve_s1
from planner.timefunction import harmonic_time


@pytest.fixture(scope="module")
def tube():
    return fig6_tube()


@pytest.fixture(scope="module")
def bend():
    mesh = curved_cylinder(rings=9, around=6, radius=1.0, bend_radius=3.0)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    return mesh, h, oc, ow


def test_band_cycles_follow_stokes_and_cut_an_offset_pair(tube):
    mesh, h, oc, ow, a, b = tube
    u = arc_height(mesh, oc, energy_weights(mesh), h)
    assert abs(u[mesh.loops[0].vertices]).max() == 0 and u.max() > 2.5  # ≈ distance up
    bands = band_cycles(mesh, u, PC)
    assert len(bands) >= 10 and all(len(c.loops) == 1 for c in bands)
    # the helical S1 placement of the offset pair: Stokes, ∮_γ σ_c = P Σ_R k on every band
    s1 = solve_s1(mesh, oc, ow, ConstraintSet((FaceIndex(a, 1), FaceIndex(b, -1))), PC, PW)
    k = np.zeros(mesh.n_faces, dtype=int)
    k[a], k[b] = 1, -1
    for c in bands:
        assert c.integral(s1.course.sigma) == pytest.approx(PC * k[c.region].sum(), abs=1e-9)
    cut = [c for c in bands if c.region[a] != c.region[b]]
    assert len(cut) >= 3 and unbalanced(k, bands) == len(cut)


def test_band_balancing_moves_the_pair_into_one_band_and_keeps_it(tube):
    mesh, h, oc, ow, a, b = tube
    start = np.zeros(mesh.n_faces, dtype=int)
    start[a], start[b] = 1, -1
    first = plan_s2(mesh, oc, ow, None, PC, PW, time=h, start_course_indices=start,
                    max_iterations=0, band_width=1.0)
    res = plan_s2(mesh, oc, ow, None, PC, PW, time=h, start_course_indices=start,
                  band_width=1.0)
    log = first.bands
    assert log.unbalanced_before >= 3 and log.unbalanced_after == 0
    assert log.moves >= 1 and log.cancellations == 0
    assert np.abs(first.k_c).sum() == 2  # the pair is kept, not cancelled
    # every band now carries no period; the pair, now inside one band, still winds once
    # (bands are no guarantee: module docstring), and the helix loop behind them removes it
    assert first.cycles and all(abs(c.integral(first.sigma_c)) < 1e-9 for c in first.cycles)
    assert first.helices_after == 1
    assert res.helices_after == 0 and res.check.ok, res.check.lines()
    assert all(abs(c.integral(res.sigma_c)) < 1e-9 for c in res.cycles)
    assert "bands:" in res.log[0].actions[0]
    assert res.lower_bound <= res.objective


def test_restore_puts_cancelled_pairs_back_without_a_helix(bend):
    mesh, h, oc, ow = bend
    plain = plan_s2(mesh, oc, ow, None, 0.15, 0.15, time=h, restore_rounds=0)
    res = plan_s2(mesh, oc, ow, None, 0.15, 0.15, time=h, restore_rounds=2)
    assert plain.restore is None and plain.helices_after == 0
    assert res.restore.candidates >= 1 and res.restore.restored >= 1
    assert res.restore.energy_after < res.restore.energy_before
    assert res.helices_after == 0 and res.check.ok, res.check.lines()
    assert np.abs(res.k_c).sum() > np.abs(plain.k_c).sum()  # more short-row ends
    assert res.objective_c < plain.objective_c
    assert any("restore" in a for e in res.log for a in e.actions)
    assert all(int(res.k_c[c.region].sum()) == 0 for c in res.cycles)  # reported cycles hold


def test_restore_reverts_when_every_trace_finds_a_helix(bend):
    mesh, h, oc, ow = bend
    P = 0.2
    knoppel = plan_s2(mesh, oc, ow, None, P, P, time=h, max_iterations=0, refine_rounds=0)
    plus, minus = np.nonzero(knoppel.k_c > 0)[0], np.nonzero(knoppel.k_c < 0)[0]
    assert len(plus) >= 2
    removed = [{int(p): int(knoppel.k_c[p]), int(m): int(knoppel.k_c[m])}
               for p, m in zip(plus, minus, strict=False)]
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    course = S2Form(mesh, compile_system(mesh, cset, "course", P), oc, energy_weights(mesh))
    k = course.optimise_rest(mesh, np.zeros(course.sys.n_integers, dtype=np.int64))
    sigma, energy, _ = course.solve(k)
    calls = []

    def helical(kk):
        calls.append(np.abs(course.faces(kk)).sum())
        return {int(plus[0])}

    mover = Mover(course, k, sigma, energy)
    log = restore_pairs(mover, removed, np.ones(mesh.n_faces, bool), helical, rounds=2)
    assert log.candidates == len(removed) and log.rounds == len(calls) >= 1
    assert log.restored == 0 and np.array_equal(mover.k, k) and mover.energy == energy
    assert np.allclose(mover.sigma, sigma)
    mover = Mover(course, k, sigma, energy)
    log = restore_pairs(mover, removed, np.ones(mesh.n_faces, bool), lambda kk: set(), 2)
    assert log.restored >= 1 and log.rounds == 1 and mover.energy < energy
    # the mover's σ is the exact solve of its integers
    exact, e_exact, _ = course.solve(mover.k)
    assert np.allclose(mover.sigma, exact, atol=1e-8) and mover.energy == pytest.approx(e_exact)


@pytest.mark.slow
@pytest.mark.corpus
@pytest.mark.parametrize("factor, short_rows", [(0.5, 10), (0.25, 2)])
def test_s2_is_helix_free_on_the_sock_at_the_fine_period(shared, factor, short_rows):
    from benchmarks.knitgraph import MODELS, model_ends
    from planner.mesh.load import load_mesh

    rel, how = next((r, w) for n, r, w in MODELS if n == "sock")
    mesh = load_mesh(shared / "meshes" / rel)
    start, end, vtx = model_ends(mesh, how)
    h = harmonic_time(mesh, start, end, vtx)
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths))
    res = plan_s2(mesh, oc, ow, None, P, P, time=h)
    assert res.helices_before > 0 and res.helices_after == 0
    assert res.check.ok, res.check.lines()
    assert np.abs(res.k_c).sum() >= short_rows  # short rows remain
    if factor == 0.25:
        # the toe's −4/−3 wale faces made helices with no course singular ends: split
        actions = [a for e in res.log for a in e.actions]
        assert any("split off faces" in a for a in actions)
        assert np.abs(res.k_w).max() == 1
