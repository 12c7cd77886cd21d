"""The NumPy rounding the tracer's vectorised forms rely on to give the same numbers as the
loops they replaced (bit for bit): the mean of a 3-vector is its left-to-right sum over 3
(``curves``: the per-face centre value of a singular face), and ``np.linalg.norm`` along the
rows of a few 3-vectors is the square root of each row's squares summed left to right
(``joins.nearest``). On triples spread over forty orders of magnitude, where the order of a
sum shows."""

from __future__ import annotations

import math

import numpy as np


def _triples(n: int = 20000) -> np.ndarray:
    rng = np.random.default_rng(7)
    return rng.standard_normal((n, 3)) * np.exp(rng.uniform(-46, 46, (n, 3)))


def test_the_mean_of_a_3_vector_is_its_sum_left_to_right_over_3():
    h = _triples()
    means = np.array([float(row.mean()) for row in h])
    assert np.array_equal(((h[:, 0] + h[:, 1]) + h[:, 2]) / 3.0, means)
    # the check can tell the orders apart: summed right to left, some differ
    assert not np.array_equal((h[:, 0] + (h[:, 1] + h[:, 2])) / 3.0, means)


def test_row_norms_are_root_sums_of_squares_left_to_right():
    h = _triples() * 1e-20  # squares stay finite
    for k in (1, 2, 3, 4, 5, 8):  # a join has a few candidates
        for at in range(0, 2000 * k, k):
            x = h[at:at + k]
            want = [math.sqrt((a * a + b * b) + c * c) for a, b, c in x.tolist()]
            assert np.linalg.norm(x, axis=1).tolist() == want
