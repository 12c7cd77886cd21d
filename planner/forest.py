"""Climbing a forest given as parent pointers, all nodes at once (pointer doubling).

Conventions: ``parent[v]`` is v's parent and ``parent[r] == r`` for a root; ``weight[v]`` is the
weight of the step from v to its parent (a root's weight is ignored: it is taken as 0). The
pointers must form a forest (no cycle other than a root's self-loop).

``climb`` returns, for every node, its root and the sum of the step weights on its path to the
root. Each round doubles the length of the jump (``jump = jump[jump]``) and adds the weight of
the half it skips, so a path of length L takes ⌈log₂ L⌉ + 1 rounds of NumPy gathers instead
of L Python steps (the tracer's chains, the texture's spanning tree and the UI's mesh preview
all have paths of hundreds to thousands of nodes).
"""

from __future__ import annotations

import numpy as np


def climb(parent: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(root of every node, sum of the step weights from the node to its root)."""
    jump = np.asarray(parent, dtype=np.int64).copy()
    is_root = jump == np.arange(len(jump))
    total = np.where(is_root, 0, weight)
    while True:
        twice = jump[jump]
        if np.array_equal(twice, jump):
            return jump, total
        total = total + total[jump]
        jump = twice
