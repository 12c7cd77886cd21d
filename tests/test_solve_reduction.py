"""Incremental LLL (planner.solve.reduction): same lattice, LLL conditions, shortest vector."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planner.solve.reduction import LLL_DELTA, lll


def random_basis(seed: int, n: int) -> np.ndarray:
    """A skewed basis: a random matrix times 3n random elementary column operations
    (b_i += m b_j, |m| ≤ 3), so LLL has real work (many swaps)."""
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n, n))
    for _ in range(3 * n):
        i, j = rng.choice(n, 2, replace=False)
        B[:, i] += rng.integers(-3, 4) * B[:, j]
    return B


def assert_lll_reduced(R: np.ndarray, delta: float) -> None:
    d = np.abs(np.diagonal(R))
    n = len(d)
    for k in range(n):
        for j in range(k):
            assert abs(R[j, k]) <= 0.5 * d[j] * (1 + 1e-9), (j, k)
    for k in range(1, n):
        assert R[k, k] ** 2 + R[k - 1, k] ** 2 >= delta * R[k - 1, k - 1] ** 2 * (1 - 1e-9)


@pytest.mark.parametrize("seed,n", [(0, 2), (1, 3), (2, 5), (3, 8), (4, 12), (5, 20), (6, 40)])
def test_same_lattice_and_lll_conditions(seed, n):
    B = random_basis(seed, n)
    red = lll(B)
    U = red.U
    np.testing.assert_array_equal(U, np.rint(U))  # integer
    assert abs(round(np.linalg.det(U))) == 1  # unimodular: same lattice
    assert abs(np.linalg.det(U) - round(np.linalg.det(U))) < 1e-6
    np.testing.assert_allclose(B @ U, red.basis, atol=1e-9 * np.abs(B).max() * n)
    # R is the Gram–Schmidt factor of the returned basis: basis = Q R, Q orthonormal
    np.testing.assert_allclose(red.basis.T @ red.basis, red.R.T @ red.R,
                               rtol=1e-9, atol=1e-9 * np.abs(red.basis).max() ** 2 * n)
    assert np.allclose(red.R, np.triu(red.R))
    assert_lll_reduced(red.R, LLL_DELTA)
    if n >= 5:
        assert red.swaps > 0  # the skewed input was not already reduced


@pytest.mark.parametrize("seed", range(8))
def test_first_vector_against_brute_force_shortest(seed):
    """LLL's first vector is within 2^((n−1)/2) of the shortest (δ = 0.99: a bit more); on
    tiny lattices it is usually the shortest itself. Brute force over a coefficient box that
    provably holds the shortest vector (|z_i| ≤ ‖b_1‖·‖row i of B⁻¹‖) gives the oracle."""
    n = 2 + seed % 3
    B = random_basis(100 + seed, n)
    red = lll(B)
    first = np.linalg.norm(red.basis[:, 0])
    Binv = np.linalg.inv(red.basis)
    box = [int(np.ceil(first * np.linalg.norm(Binv[i]))) for i in range(n)]
    shortest = min(np.linalg.norm(red.basis @ np.array(z, dtype=float))
                   for z in itertools.product(*[range(-b, b + 1) for b in box]) if any(z))
    alpha = 1.0 / (LLL_DELTA - 0.25)
    assert first <= alpha ** ((n - 1) / 2) * shortest * (1 + 1e-12)
    if n == 2:  # size-reduced and ‖b2‖² ≥ δ‖b1‖²: b1 is shortest up to 1/√δ
        assert first <= shortest / np.sqrt(LLL_DELTA) * (1 + 1e-12)
    # the same shortest length in the input lattice (brute force on B's own coefficients)
    Binv0 = np.linalg.inv(B)
    box0 = [int(np.ceil(shortest * np.linalg.norm(Binv0[i]))) for i in range(n)]
    if np.prod([2 * b + 1 for b in box0]) <= 200_000:
        shortest0 = min(np.linalg.norm(B @ np.array(z, dtype=float))
                        for z in itertools.product(*[range(-b, b + 1) for b in box0]) if any(z))
        assert shortest0 == pytest.approx(shortest, rel=1e-9)


def test_already_reduced_basis_is_left_alone():
    B = np.diag([1.0, 2.0, 3.0])
    red = lll(B)
    assert red.swaps == 0
    np.testing.assert_array_equal(red.U, np.eye(3))


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match="m ≥ n"):
        lll(np.ones((2, 3)))
    with pytest.raises(ValueError, match="δ"):
        lll(np.eye(2), delta=1.5)


def test_stopped_reduction_is_still_a_basis_of_the_lattice():
    import time

    B = random_basis(9, 30)
    red = lll(B, stop_at=time.perf_counter() - 1.0)  # already past: stops at once
    assert not red.reduced
    assert abs(round(np.linalg.det(red.U))) == 1
    np.testing.assert_array_equal(red.U, np.rint(red.U))
    np.testing.assert_allclose(B @ red.U, red.basis, atol=1e-9 * np.abs(B).max() * 30)
    assert lll(B).reduced
