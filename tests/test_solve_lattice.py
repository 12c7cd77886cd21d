"""Exact integer least squares (LLL + Schnorr–Euchner) against brute-force enumeration."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planner.solve import integer_least_squares, lll_reduce


def brute(H, c, box):
    lo = np.floor(c).astype(int) - box
    best = (np.inf, None)
    for dk in itertools.product(range(2 * box + 2), repeat=len(c)):
        k = lo + np.array(dk)
        d = k - c
        best = min(best, (float(d @ H @ d), tuple(k)), key=lambda t: t[0])
    return best


@pytest.mark.parametrize("seed", range(12))
def test_matches_brute_force_on_correlated_quadratics(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed % 2
    # nearly singular, strongly correlated: the optimum can lie far from round(c)
    B = rng.normal(size=(n, n))
    H = B @ B.T + 1e-3 * np.eye(n)
    H += 20.0 * np.outer(np.ones(n), np.ones(n))
    c = rng.normal(size=n) * 4
    res = integer_least_squares(H, c)
    value, k = brute(H, c, 6)
    assert res.complete
    assert res.value == pytest.approx(value, rel=1e-9, abs=1e-12)
    assert tuple(res.k) == k


def test_optimum_outside_the_rounding_box():
    # cheap only along (−1, 3): every floor/ceil neighbour of c is worse than (0, −1)
    v = np.array([-1.0, 3.0])
    H = 100 * np.eye(2) - 99.9 * np.outer(v, v) / (v @ v)
    c = np.array([-0.55, 0.25])
    res = integer_least_squares(H, c)
    box = min(float((np.array(k) - c) @ H @ (np.array(k) - c))
              for k in itertools.product((-1, 0), (0, 1)))
    assert tuple(res.k) == (0, -1)
    assert res.value < 0.5 * box
    assert res.value == pytest.approx(brute(H, c, 8)[0])


def test_lll_is_unimodular_and_spans_the_same_lattice():
    rng = np.random.default_rng(3)
    B = rng.normal(size=(4, 4)) @ np.array([[1, 5, 7, 2], [0, 1, 9, 4], [0, 0, 1, 8],
                                             [0, 0, 0, 1]], dtype=float)
    Bred, U = lll_reduce(B)
    assert np.allclose(U, np.rint(U)) and abs(round(np.linalg.det(U))) == 1
    np.testing.assert_allclose(B @ U, Bred, atol=1e-9)
    assert np.linalg.norm(Bred, axis=0).max() < np.linalg.norm(B, axis=0).max()


def test_empty_and_one_dimensional():
    assert integer_least_squares(np.zeros((0, 0)), np.zeros(0)).k.shape == (0,)
    res = integer_least_squares(np.array([[3.0]]), np.array([2.6]))
    assert list(res.k) == [3] and res.value == pytest.approx(3 * 0.16)
