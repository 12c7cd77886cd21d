"""Exactness of the integer searches against an independent exact optimum (issue 16, item 4).

The oracle (``exact_oracle``) enumerates every integer point of a box that provably holds
every optimum (its docstring says why: the box comes from the gap between a feasible point's
energy and the continuous minimum), using dense numpy only. Compared here:

* ``solve_form`` (S1) where it flags ``proven_optimal``: the same minimum energy, the same
  integers where the minimiser is unique, its lower bound below it. The instances put free
  face indices side by side (strongly coupled integers), so that in several of them rounding
  the continuous solution is not optimal (counted: a search that only rounded would fail).
* ``solve_form`` on integers tied by dependent rows (free faces with boundary alignment:
  Stokes ties Σ k = 0), which it solves by a penalty and does not flag ``proven_optimal``:
  feasible and never below the optimum, and its ``lower_bound`` (the whole system's
  continuous relaxation) never above it (it was, in 37 of 40 cases, before this test found
  it). A strict xfail states the one limitation left: it misses the optimum in 5 of 40 cases
  (≤ 8 % above).
* ``integer_least_squares``: the same minimum as the enumeration of its provable box.
"""

from __future__ import annotations

import numpy as np
import pytest
from exact_oracle import SystemOracle, exact_closest, exact_optimum

from planner.constraints import ConstraintSet, FaceIndex, compile_system
from planner.dec import energy_weights
from planner.mesh.generate import cap, cylinder
from planner.solve import integer_least_squares, solve_form, solve_relaxed

SEEDS = range(30)


def _free_cluster(seed: int):
    """A small jittered tube, a cluster of 2-4 faces sharing edges with free indices (course
    or wale form, automatic rows as ``plan`` compiles them, no boundary alignment so no
    integers are tied), ω = the height gradient (course) plus noise of 0.6 P."""
    rng = np.random.default_rng(seed)
    mesh = cylinder(rings=3 + seed % 2, around=4 + seed % 3, height=1.5, jitter=0.3, seed=seed)
    form = ("course", "wale")[seed % 2]
    P = float(rng.uniform(0.4, 1.2))
    f0 = int(rng.integers(mesh.n_faces))
    ef = mesh.edge_faces
    near = sorted({int(f) for e in np.nonzero((ef == f0).any(axis=1))[0] for f in ef[e]
                   if f >= 0})
    faces = near[:int(rng.integers(2, 5))]
    cset = ConstraintSet(tuple(FaceIndex(f, None, form) for f in faces),
                         boundary_alignment=False)
    system = compile_system(mesh, cset, form, P)
    z = mesh.vertices[:, 2]
    i, j = mesh.edges.T
    omega = (z[j] - z[i]) * (form == "course") + rng.normal(0.0, 0.6 * P, mesh.n_edges)
    return mesh, system, omega, energy_weights(mesh), P


def _above(x: float, optimum: float) -> bool:
    """x lies above the optimum by more than rounding."""
    return x > optimum * (1 + 1e-9) + 1e-12


def _integers(system, sol) -> np.ndarray:
    return np.array([sol.integers[lab] for lab in system.integer_labels], dtype=np.int64)


def _rounding_is_optimal(system, omega, w, value: float) -> bool:
    orc = SystemOracle.of(system, omega, w)
    k_round = np.rint(orc.continuous({})[0])
    return bool(orc.energies(k_round[None, :])[0] <= value * (1 + 1e-9) + 1e-15)


def test_s1_reaches_the_enumerated_optimum():
    not_rounding = 0
    for seed in SEEDS:
        mesh, system, omega, w, P = _free_cluster(seed)
        sol = solve_form(mesh, omega, w, system, P)
        k = _integers(system, sol)
        opt = exact_optimum(system, omega, w, [k])
        assert sol.proven_optimal, seed
        assert sol.objective == pytest.approx(opt.value, rel=1e-9, abs=1e-12), seed
        if opt.unique:
            assert k.tolist() == opt.k.tolist(), seed
        assert not _above(sol.lower_bound, opt.value), seed
        not_rounding += not _rounding_is_optimal(system, omega, w, opt.value)
    # the instances are not all solved by rounding the continuous optimum
    assert not_rounding >= 5, not_rounding


def _tied(seed: int):
    """A free index on every face of a tiny tube or cap, boundary alignment on (σ = 0 on the
    boundary, so Stokes ties the face integers: Σ k = 0), random positive weights."""
    make = [lambda: cylinder(rings=2, around=3, height=1.0),
            lambda: cylinder(rings=2, around=4, height=1.0), lambda: cap(rings=1, around=4),
            lambda: cap(rings=1, around=5), lambda: cap(rings=2, around=3)]
    mesh = make[seed // 8]()
    cset = ConstraintSet(tuple(FaceIndex(f, None, "course") for f in range(mesh.n_faces)),
                         boundary_tight=False)
    system = compile_system(mesh, cset, "course", 1.0)
    rng = np.random.default_rng(seed % 8)
    return mesh, system, rng.normal(0.0, 0.45, mesh.n_edges), rng.uniform(0.5, 2.0,
                                                                          mesh.n_edges)


@pytest.fixture(scope="module")
def tied_cases():
    """(seed, solution, its integers, exact optimum) of the 40 tied instances, solved once."""
    out = []
    for seed in range(40):
        mesh, system, omega, w = _tied(seed)
        sol = solve_form(mesh, omega, w, system, 1.0)
        k = _integers(system, sol)
        own = exact_optimum(system, omega, w, fixed=dict(enumerate(k.tolist())))
        out.append((seed, sol, own, exact_optimum(system, omega, w, [k])))
    return out


def test_s1_on_tied_integers_is_feasible_and_not_below_the_optimum(tied_cases):
    for seed, sol, own, opt in tied_cases:
        assert not sol.proven_optimal, seed  # the penalty path does not claim it
        assert sol.max_residual <= 1e-9, seed
        # its energy is that of its own integers (feasible), so not below the optimum
        assert sol.objective == pytest.approx(own.value, rel=1e-9, abs=1e-12), seed
        assert not _above(opt.value, sol.objective), seed


PENALTY_LIMIT = ("known limitation: S1's penalty path for integers tied by dependent rows "
                 "(Stokes, free faces with boundary alignment) ends at a feasible but not "
                 "optimal point in 5 of these 40 cases (up to 8 % above the optimum); it does "
                 "not flag them proven_optimal")


def test_s1_lower_bound_on_tied_integers_is_below_the_optimum(tied_cases):
    """(It was above the optimum in 37 of these 40 cases, up to 5.3 times, while it came from
    the reduced problem's KKT point; it is the whole system's relaxation now.)"""
    assert not [seed for seed, sol, _, opt in tied_cases if _above(sol.lower_bound, opt.value)]


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=PENALTY_LIMIT)
def test_s1_on_tied_integers_reaches_the_optimum(tied_cases):
    assert not [seed for seed, sol, _, opt in tied_cases if _above(sol.objective, opt.value)]


def test_the_relaxation_is_below_the_optimum_on_tied_integers(tied_cases):
    """The continuous relaxation (``solve_relaxed``) is the valid bound there."""
    for seed, _, _, opt in tied_cases:
        mesh, system, omega, w = _tied(seed)
        assert not _above(solve_relaxed(system, omega, w).objective, opt.value), seed


@pytest.mark.parametrize("seed", range(24))
def test_integer_least_squares_matches_its_provable_box(seed):
    rng = np.random.default_rng(1000 + seed)
    n = 2 + seed % 4
    B = rng.normal(size=(n, n))
    # correlated and ill-conditioned (cheap along one random direction): the optimum is
    # often not round(c)
    v = rng.normal(size=n)
    H = B @ B.T + 1e-2 * np.eye(n) + 30.0 * np.outer(v, v) / (v @ v)
    c = rng.normal(size=n) * 3
    res = integer_least_squares(H, c)
    opt = exact_closest(H, c)
    assert res.complete
    assert res.value == pytest.approx(opt.value, rel=1e-9, abs=1e-12)
    d = res.k - c
    assert float(d @ H @ d) == pytest.approx(res.value, rel=1e-12, abs=1e-14)
    if opt.unique:
        assert res.k.tolist() == opt.k.tolist()


def test_the_oracle_box_holds_the_optimum_of_a_wider_box():
    """The box is as wide as the docstring's argument says and no wider is needed: on a few
    instances an enumeration of the box grown by 2 in every direction finds nothing better."""
    for seed in (1, 12, 28):
        _, system, omega, w, _ = _free_cluster(seed)
        orc = SystemOracle.of(system, omega, w)
        opt = exact_optimum(system, omega, w)
        grown = [np.arange(r[0] - 2, r[-1] + 3) for r in orc.box(opt.upper, {})]
        grid = np.stack(np.meshgrid(*grown, indexing="ij"), axis=-1).reshape(-1, len(grown))
        assert orc.energies(grid).min() == pytest.approx(opt.value, rel=1e-12)
