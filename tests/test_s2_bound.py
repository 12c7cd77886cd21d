"""The face-separable lower bound: below the exact optimum, above the relaxation's ~0.

The exact optimum comes from ``exact_oracle`` (enumeration of a box that provably holds every
optimum), not from a guessed range of integers; only public entry points are used
(``planner.constraints.compile_system`` with a free ``FaceIndex`` on every face, as S2 compiles
its systems, and ``planner.s2.bound``)."""

from __future__ import annotations

import numpy as np
import pytest
from exact_oracle import exact_optimum
from material import MESHES

from planner.constraints import ConstraintSet, FaceIndex, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cap, cylinder
from planner.s2 import plan_s2
from planner.s2.bound import face_separable_bound, multiscale_bound, region_bound
from planner.timefunction import harmonic_time

P = 1.0


def _free_system(mesh, period: float = P, boundary_alignment: bool = True):
    """A free course index on every face, boundary alignment (σ = 0 on the boundary), no
    boundary-tight path: S2's course system without its paths."""
    cset = ConstraintSet(tuple(FaceIndex(f, None, "course") for f in range(mesh.n_faces)),
                         boundary_alignment=boundary_alignment, boundary_tight=False)
    return compile_system(mesh, cset, "course", period)


def _instances():
    """(name, mesh, weights, ω): tubes of 3 and 4 around with random positive weights (their
    cotan weights are clamped to 1e-3 on obtuse edges, which makes the enumeration box too
    large), one-ring caps with their own cotan weights, ω with noise of 0.45 P."""
    out = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        tube = cylinder(rings=2, around=3 + seed % 2, radius=1.0, height=1.0)
        out.append((f"tube-{seed}", tube, rng.uniform(0.5, 2.0, tube.n_edges),
                    rng.normal(0.0, 0.45 * P, tube.n_edges)))
        hat = cap(rings=1, around=4 + seed % 3)
        out.append((f"cap-{seed}", hat, energy_weights(hat),
                    rng.normal(0.0, 0.45 * P, hat.n_edges)))
    return out


@pytest.mark.parametrize("name, mesh, w, omega", _instances(), ids=lambda v: v
                         if isinstance(v, str) else "")
def test_bound_never_exceeds_the_exact_optimum(name, mesh, w, omega):
    system = _free_system(mesh)
    assert system.n_integers == mesh.n_faces
    opt = exact_optimum(system, omega, w)
    lb = face_separable_bound(system, omega, w, mesh)
    assert 0.0 < lb <= opt.value * (1 + 1e-12)
    rng = np.random.default_rng(len(name))
    for _ in range(20):  # any partition into regions, connected or not, is a valid bound
        labels = rng.integers(0, rng.integers(1, mesh.n_faces + 1), mesh.n_faces)
        assert region_bound(mesh, system, omega, w, labels) <= opt.value * (1 + 1e-12)
    assert lb <= multiscale_bound(mesh, system, omega, w) <= opt.value * (1 + 1e-12)


def test_the_bounds_are_not_loose_on_the_small_instances():
    """A bound of 0 would pass the test above: on these instances the face-separable bound
    reaches at least half of the exact optimum (measured: 0.58 to 0.97 of it)."""
    ratios = []
    for _, mesh, w, omega in _instances():
        system = _free_system(mesh)
        ratios.append(face_separable_bound(system, omega, w, mesh)
                      / exact_optimum(system, omega, w).value)
    assert min(ratios) > 0.5, ratios


def test_bound_is_zero_for_an_exact_form_and_positive_with_curl():
    mesh = cylinder(rings=5, around=8, radius=1.0, height=2.0)
    h = harmonic_time(mesh, [0], [1])
    oc, _ = guidance_forms(mesh, h)
    # ∇h/|∇h| on a straight tube is exact and vanishes on the boundary rings
    lb = face_separable_bound(_free_system(mesh), oc, energy_weights(mesh), mesh)
    assert lb == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(7)
    noisy = oc + rng.normal(0.0, 0.2, mesh.n_edges)
    assert face_separable_bound(_free_system(mesh), noisy, energy_weights(mesh),
                                mesh) > 1e-3


def test_bound_counts_pinned_boundary_edges_in_full():
    """With ω = c on every edge and P huge, the faces cost nothing beyond the pins, which cost
    Σ_boundary w c² exactly (σ = 0 there)."""
    mesh = cap(rings=3, around=6)
    omega = np.full(mesh.n_edges, 0.01)
    system = _free_system(mesh, 1e6)
    w = energy_weights(mesh)
    lb = face_separable_bound(system, omega, w, mesh)
    pins = w[mesh.boundary_edges] @ np.full(len(mesh.boundary_edges), 1e-4)
    assert lb >= pins - 1e-15
    # the energy of k = 0, minimised over σ by the oracle
    zero = exact_optimum(system, omega, w, fixed={j: 0 for j in range(system.n_integers)})
    assert lb <= zero.value + 1e-12


def _cycle_rows(mesh, cycles) -> np.ndarray:
    rows = np.zeros((len(cycles), mesh.n_edges))
    for r, c in enumerate(cycles):
        rows[r, c.edges] = c.signs
    return rows


@pytest.mark.parametrize("around, seed", [(4, 0), (6, 2)])
def test_s2_reports_bounds_below_the_exact_optimum_and_its_own_energy(around, seed):
    """plan_s2 on a one-ring cap (ω noisy, so it has helices to eliminate): each form's
    reported lower bound lies below the exact optimum of its system with the helix cycles it
    kept (rows ∮_γ σ = 0), and its reported objective is the energy of its own integers."""
    mesh = cap(rings=1, around=around)
    h = harmonic_time(mesh, [mesh.loops[0].id], [], [mesh.n_vertices - 1])
    oc, ow = guidance_forms(mesh, h)
    rng = np.random.default_rng(seed)
    oc = oc + rng.normal(0.0, 0.3, mesh.n_edges)
    ow = ow + rng.normal(0.0, 0.3, mesh.n_edges)
    period = float(rng.uniform(0.3, 0.8))
    res = plan_s2(mesh, oc, ow, None, period, period, time=h)
    w = energy_weights(mesh)
    for system, omega, objective, bound, k_faces, rows in (
            (res.course_system, oc, res.objective_c, res.lower_bound_c, res.k_c,
             _cycle_rows(mesh, res.cycles)),
            (res.wale_system, ow, res.objective_w, res.lower_bound_w, res.k_w, None)):
        mine = {j: int(k_faces[f]) for j, f in enumerate(system.integer_faces) if f >= 0}
        own = exact_optimum(system, omega, w, fixed=mine, rows=rows)
        assert objective == pytest.approx(own.value, rel=1e-9, abs=1e-12)
        opt = exact_optimum(system, omega, w, rows=rows)
        assert 0.0 < bound <= opt.value * (1 + 1e-9) <= objective * (1 + 1e-9) + 1e-12


def test_s2_reports_the_region_bound_below_its_objective():
    from planner.mesh.load import load_mesh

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
    system, w = _free_system(mesh), energy_weights(mesh)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    lo, hi = float(np.median(lengths)), float(np.ptp(c, axis=0).max()) + 1e-12
    want = face_separable_bound(system, omega, w, mesh)
    for size in np.geomspace(lo, hi, 12):
        for shift in (0.0, 0.5):
            cells = np.floor((c - c.min(axis=0)) / size + shift).astype(np.int64)
            labels = np.unique(cells, axis=0, return_inverse=True)[1].ravel()
            want = max(want, region_bound(mesh, system, omega, w, labels))
    assert multiscale_bound(mesh, system, omega, w) == pytest.approx(want, rel=1e-12)
