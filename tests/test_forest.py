"""``planner.forest.climb`` against a plain walk up the parent pointers, on random forests."""

from __future__ import annotations

import numpy as np
import pytest

from planner.forest import climb


def walk(parent: np.ndarray, weight: np.ndarray) -> tuple[list[int], list[float]]:
    roots, totals = [], []
    for v in range(len(parent)):
        total = 0.0
        while parent[v] != v:
            total += weight[v]
            v = parent[v]
        roots.append(v)
        totals.append(total)
    return roots, totals


def random_forest(rng: np.random.Generator, n: int) -> np.ndarray:
    order = rng.permutation(n)
    parent = np.arange(n)
    for k in range(1, n):  # each node's parent comes before it in a random order, or is itself
        if rng.random() > 0.1:
            parent[order[k]] = order[rng.integers(0, k)]
    return parent


@pytest.mark.parametrize("seed", range(6))
def test_climb_equals_a_plain_walk(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    parent = random_forest(rng, n)
    steps = rng.integers(0, 5, n)
    roots, totals = climb(parent, steps)
    want_roots, want_totals = walk(parent, steps)
    assert roots.tolist() == want_roots and totals.tolist() == want_totals
    assert np.all(parent[roots] == roots)  # every answer is a root
    depth = climb(parent, np.ones(n, dtype=np.int64))[1]
    children = np.flatnonzero(parent != np.arange(n))
    assert np.all(depth[children] == depth[parent[children]] + 1)  # one more than the parent


def test_a_long_path_and_the_root_weight_ignored():
    n = 5000  # a single chain: 13 doubling rounds instead of 5000 steps
    parent = np.maximum(np.arange(n) - 1, 0)
    roots, depth = climb(parent, np.full(n, 7, dtype=np.int64))  # root's own weight 7: ignored
    assert np.all(roots == 0) and depth.tolist() == [7 * v for v in range(n)]
    assert parent.tolist() == np.maximum(np.arange(n) - 1, 0).tolist()  # input not changed
