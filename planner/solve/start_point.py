"""A good first point for the closest-vector search: Babai's point, then descent.

Conventions: minimise ``f(z) = ‖R z − y‖²`` over integer z, R upper triangular (n × n) with the
columns of R an LLL-reduced basis. Babai's nearest plane: ``z_i = round((y_i − Σ_{j>i} R_ij
z_j) / R_ii)`` from i = n−1 down. Descent then moves along one basis vector, ``z ± e_i``, or
two, ``z ± e_i ± e_j``, while some move lowers f. With ``G = RᵀR`` and ``g = Rᵀ(R z − y)``:
``f(z + s e_i) − f(z) = G_ii + 2 s g_i`` and ``f(z + s e_i + u e_j) − f(z) = G_ii + G_jj
+ 2 s u G_ij + 2 s g_i + 2 u g_j`` (s, u = ±1), all evaluated at once. Short, nearly orthogonal
basis vectors make these the moves most likely to help; the search's radius then starts lower,
and it prunes more from the first node.
"""

from __future__ import annotations

import numpy as np

from planner.solve.tolerances import RADIUS_RTOL

MAX_DESCENT_MOVES = 10_000  # each move lowers f; this only bounds a pathological loop


def babai(R: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Babai's nearest-plane point (module docstring)."""
    n = len(y)
    z = np.zeros(n)
    for i in range(n - 1, -1, -1):
        z[i] = round((y[i] - float(R[i, i + 1:] @ z[i + 1:])) / R[i, i])
    return z


def descend(R: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Single and pair basis-vector moves from z while one lowers f (module docstring)."""
    z = np.array(z, dtype=float, copy=True)
    n = len(z)
    if n == 0:
        return z
    G = R.T @ R
    gd = np.diagonal(G).copy()
    r = R @ z - y
    pair_base = gd[:, None] + gd[None, :]
    for _ in range(MAX_DESCENT_MOVES):
        g = R.T @ r
        f = float(r @ r)
        slack = RADIUS_RTOL * f  # a move must gain more than rounding noise
        single = np.concatenate([gd + 2 * g, gd - 2 * g])
        i = int(np.argmin(single))
        if single[i] < -slack:
            s = 1.0 if i < n else -1.0
            z[i % n] += s
            r += s * R[:, i % n]
            continue
        best = (0.0, 0, 0, 0.0, 0.0)
        for s in (1.0, -1.0):
            for u in (1.0, -1.0):
                D = pair_base + 2 * s * u * G + 2 * s * g[:, None] + 2 * u * g[None, :]
                np.fill_diagonal(D, np.inf)
                a, b = np.unravel_index(int(np.argmin(D)), D.shape)
                if D[a, b] < best[0]:
                    best = (float(D[a, b]), int(a), int(b), s, u)
        if best[0] >= -slack:
            break
        _, a, b, s, u = best
        z[a] += s
        z[b] += u
        r += s * R[:, a] + u * R[:, b]
    return z
