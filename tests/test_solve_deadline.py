"""S1 deadline: an unfinished search says so, returns its best point and a true lower bound."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planner import dec
from planner.constraints import ConstraintSet, StripePlacement, SurfacePoint, compile_system
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.solve import integer_least_squares, solve_form
from planner.solve.start_point import babai, descend
from planner.timefunction import harmonic_time


def hard_quadratic(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A dense, badly conditioned H (correlated as the cylinder's are) and a random target."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n))
    H = X @ X.T / n + 0.05 * np.eye(n) + 2.0 * np.outer(np.ones(n), np.ones(n)) / n
    return H, rng.normal(size=n) * 3


def value(H, c, k):
    d = np.asarray(k, dtype=float) - c
    return float(d @ H @ d)


def test_node_cap_gives_best_point_and_a_true_lower_bound():
    H, c = hard_quadratic(30, 0)
    full = integer_least_squares(H, c)
    assert full.complete and full.stopped_by == ""
    assert full.lower_bound == pytest.approx(full.value)
    cut = integer_least_squares(H, c, max_nodes=2048)
    assert not cut.complete and cut.stopped_by == "node cap"
    assert cut.value == pytest.approx(value(H, c, cut.k))  # the point it returns is the value
    assert cut.value >= full.value * (1 - 1e-9)
    assert cut.lower_bound <= full.value * (1 + 1e-9)  # a lower bound on the true optimum
    assert cut.lower_bound >= 0.0


@pytest.mark.parametrize("seed", range(6))
def test_stopped_search_bound_against_brute_force(seed):
    """Small instances where brute force knows the optimum: whatever the cap, the best point
    is at least the optimum and the bound at most it."""
    n = 4
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n))
    H = X @ X.T + 0.01 * np.eye(n) + 10 * np.outer(np.ones(n), np.ones(n))
    c = rng.normal(size=n) * 3
    lo = np.floor(c).astype(int) - 6
    opt = min(value(H, c, lo + np.array(d)) for d in itertools.product(range(14), repeat=n))
    for cap in (1, 5, 20, 10**6):
        res = integer_least_squares(H, c, max_nodes=cap)
        assert res.value >= opt * (1 - 1e-9) - 1e-12
        assert res.lower_bound <= opt * (1 + 1e-9) + 1e-12
        if res.complete:
            assert res.value == pytest.approx(opt, rel=1e-9, abs=1e-12)


def test_deadline_stops_the_search_and_says_so():
    H, c = hard_quadratic(120, 1)
    res = integer_least_squares(H, c, deadline_s=0.3)
    assert not res.complete and res.stopped_by == "deadline"
    assert res.seconds < 0.3 + 2.0  # the clock is read every few thousand nodes
    assert res.value == pytest.approx(value(H, c, res.k))
    assert 0.0 <= res.lower_bound <= res.value


def test_descent_never_worsens_babai():
    for seed in range(5):
        H, c = hard_quadratic(25, seed)
        L = np.linalg.cholesky(H)
        Q, R = np.linalg.qr(L.T)
        y = Q.T @ (L.T @ c)
        z0 = babai(R, y)
        z1 = descend(R, y, z0)
        assert np.all(z1 == np.rint(z1))
        f0, f1 = (float(np.sum((R @ z - y) ** 2)) for z in (z0, z1))
        assert f1 <= f0 * (1 + 1e-12)


def test_bad_deadline_is_refused():
    H, c = hard_quadratic(3, 0)
    with pytest.raises(ValueError, match="deadline_s"):
        integer_least_squares(H, c, deadline_s=0)
    with pytest.raises(ValueError, match="positive definite"):
        integer_least_squares(-np.eye(2), np.zeros(2))


def placements_case(count: int):
    m = cylinder(27, 10)
    h = harmonic_time(m, [0], [1])
    omega, _ = guidance_forms(m, h)
    rng = np.random.default_rng(7)
    faces = rng.choice(m.n_faces, count, replace=False)
    bary = rng.dirichlet([2.0, 2.0, 2.0], size=count)
    cset = ConstraintSet(tuple(StripePlacement(SurfacePoint(int(f), tuple(map(float, b))))
                               for f, b in zip(faces, bary, strict=True)))
    P = 6.0 / 20
    return m, omega, dec.energy_weights(m), compile_system(m, cset, "course", P), P


def test_solve_form_reports_not_proven_with_gap():
    m, omega, w, system, P = placements_case(90)
    sol = solve_form(m, omega, w, system, P, deadline_s=0.2)
    assert not sol.proven_optimal and sol.stopped_by == "deadline"
    assert sol.lower_bound <= sol.proven_lower_bound <= sol.objective * (1 + 1e-12)
    assert sol.gap == pytest.approx(sol.objective - sol.proven_lower_bound)
    note = sol.proof_note()
    assert note.startswith("S1 integers: best found, not proven optimal after")
    assert "deadline" in note and "gap" in note
    assert sol.max_residual <= 1e-9 * P  # the best point is still an exact solution of its k


def test_solve_form_proven_when_time_allows():
    m, omega, w, system, P = placements_case(12)
    sol = solve_form(m, omega, w, system, P, deadline_s=30)
    assert sol.proven_optimal and sol.stopped_by == "" and sol.gap == 0.0
    assert sol.proven_lower_bound == sol.objective
    assert sol.proof_note().startswith("S1 integers: proven optimal")


def test_solve_form_refuses_a_bad_deadline():
    m, omega, w, system, P = placements_case(2)
    with pytest.raises(ValueError, match="deadline_s"):
        solve_form(m, omega, w, system, P, deadline_s=-1)


@pytest.mark.parametrize("seed", range(10))
def test_search_matches_brute_force_in_a_box_that_holds_every_better_point(seed):
    """n = 5–6, correlated H. Every k with (k−c)ᵀH(k−c) ≤ v satisfies
    |k_i − c_i| ≤ √(v · (H⁻¹)_ii), so brute force over that box (v = the search's value) is an
    exact oracle: nothing in it may beat the search."""
    n = 5 + seed % 2
    rng = np.random.default_rng(1000 + seed)
    X = rng.normal(size=(n, n))
    H = X @ X.T + 0.05 * np.eye(n) + 3.0 * np.outer(np.ones(n), np.ones(n))
    c = rng.normal(size=n) * 3
    res = integer_least_squares(H, c)
    assert res.complete
    half = np.sqrt(res.value * np.diagonal(np.linalg.inv(H)))
    lo = np.ceil(c - half).astype(int)
    hi = np.floor(c + half).astype(int)
    axes = [np.arange(a, b + 1) for a, b in zip(lo, hi, strict=True)]
    assert np.prod([len(a) for a in axes]) <= 2_000_000
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n) - c
    values = np.einsum("ij,jk,ik->i", grid, H, grid)
    assert values.min() >= res.value * (1 - 1e-9) - 1e-12
    assert res.value == pytest.approx(value(H, c, res.k), rel=1e-12)
