"""The face-separable lower bound: below the exact optimum, above the relaxation's ~0."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from material import MESHES

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cap, cylinder
from planner.s2.bound import face_separable_bound, multiscale_bound, region_bound
from planner.s2.form import S2Form, with_free_faces
from planner.timefunction import harmonic_time

P = 1.0


def _form(mesh, omega):
    cset = with_free_faces(ConstraintSet(boundary_tight=False), mesh.n_faces)
    return S2Form(mesh, compile_system(mesh, cset, "course", P), omega, energy_weights(mesh))


@pytest.mark.parametrize("seed", range(4))
def test_bound_never_exceeds_the_enumerated_optimum(seed):
    """On a 3-around tube with 6 faces every k in {−1,0,1}^6 is solved exactly; the true
    optimum is at most the best of those, so the bound must stay below it."""
    mesh = cylinder(rings=2, around=3, radius=1.0, height=1.0)
    rng = np.random.default_rng(seed)
    omega = rng.normal(0.0, 0.45 * P, mesh.n_edges)
    form = _form(mesh, omega)
    assert form.sys.n_integers == mesh.n_faces == 6
    feasible = []  # k that break Stokes (Σ k ≠ 0 with σ = 0 on both rings) leave a residual
    for k in itertools.product((-1, 0, 1), repeat=6):
        _, e, res = form.solve(np.array(k, dtype=np.int64))
        if res < 1e-9:
            feasible.append(e)
    assert len(feasible) == 141  # the k in {−1,0,1}^6 with Σ k = 0
    best = min(feasible)
    lb = face_separable_bound(form.sys, omega, form.w, mesh)
    assert 0.0 < lb <= best + 1e-12
    rng2 = np.random.default_rng(100 + seed)
    for _ in range(20):  # any partition into regions, connected or not, is a valid bound
        labels = rng2.integers(0, rng2.integers(1, 7), mesh.n_faces)
        assert region_bound(mesh, form.sys, omega, form.w, labels) <= best + 1e-12
    assert lb <= multiscale_bound(mesh, form.sys, omega, form.w) <= best + 1e-12


def test_bound_is_zero_for_an_exact_form_and_positive_with_curl():
    mesh = cylinder(rings=5, around=8, radius=1.0, height=2.0)
    h = harmonic_time(mesh, [0], [1])
    oc, _ = guidance_forms(mesh, h)
    # ∇h/|∇h| on a straight tube is exact and vanishes on the boundary rings
    lb = face_separable_bound(_form(mesh, oc).sys, oc, energy_weights(mesh), mesh)
    assert lb == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(7)
    noisy = oc + rng.normal(0.0, 0.2, mesh.n_edges)
    assert face_separable_bound(_form(mesh, noisy).sys, noisy, energy_weights(mesh),
                                mesh) > 1e-3


def test_bound_counts_pinned_boundary_edges_in_full():
    """With ω = c on every edge and P huge, the faces cost nothing beyond the pins, which cost
    Σ_boundary w c² exactly (σ = 0 there)."""
    mesh = cap(rings=3, around=6)
    omega = np.full(mesh.n_edges, 0.01)
    cset = with_free_faces(ConstraintSet(boundary_tight=False), mesh.n_faces)
    sys = compile_system(mesh, cset, "course", 1e6)
    w = energy_weights(mesh)
    lb = face_separable_bound(sys, omega, w, mesh)
    pins = w[mesh.boundary_edges] @ np.full(len(mesh.boundary_edges), 1e-4)
    assert lb >= pins - 1e-15
    sigma, e, _ = S2Form(mesh, sys, omega, w).solve(np.zeros(sys.n_integers, dtype=np.int64))
    assert lb <= e + 1e-12


def test_s2_reports_the_region_bound_below_its_objective():
    from planner.mesh.load import load_mesh
    from planner.s2 import plan_s2

    mesh = load_mesh(MESHES / "hemisphere-7x32.obj")
    loops = sorted(mesh.loops, key=lambda lp: -lp.length)
    h = harmonic_time(mesh, [loops[0].id], [lp.id for lp in loops[1:]])
    oc, ow = guidance_forms(mesh, h)
    res = plan_s2(mesh, oc, ow, None, 0.2, 0.2, time=h)
    w = energy_weights(mesh)
    assert res.lower_bound_w == pytest.approx(multiscale_bound(mesh, res.wale_system, ow, w))
    assert 1e-4 < res.lower_bound_w <= res.objective_w  # the relaxation alone gives 0 here
    assert 0.0 <= res.lower_bound_c <= res.objective_c


def test_multiscale_bound_is_the_best_of_its_grid_partitions():
    """The grid cells labelled by one integer key give the partitions of
    ``np.unique(cells, axis=0)`` (the oracle here, through the public ``region_bound``)."""
    mesh = cylinder(rings=8, around=14, radius=1.0, height=2.0, jitter=0.2, seed=4)
    rng = np.random.default_rng(9)
    omega = rng.normal(0.0, 0.3 * P, mesh.n_edges)
    form = _form(mesh, omega)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    lo, hi = float(np.median(lengths)), float(np.ptp(c, axis=0).max()) + 1e-12
    want = face_separable_bound(form.sys, omega, form.w, mesh)
    for size in np.geomspace(lo, hi, 12):
        for shift in (0.0, 0.5):
            cells = np.floor((c - c.min(axis=0)) / size + shift).astype(np.int64)
            labels = np.unique(cells, axis=0, return_inverse=True)[1].ravel()
            want = max(want, region_bound(mesh, form.sys, omega, form.w, labels))
    assert multiscale_bound(mesh, form.sys, omega, form.w) == pytest.approx(want, rel=1e-12)
