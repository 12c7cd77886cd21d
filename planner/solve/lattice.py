"""Exact integer least squares: ``min_{k ∈ Z^n} (k − c)ᵀ H (k − c)`` for a positive definite H.

Method: Cholesky ``H = L Lᵀ`` turns it into a closest-vector problem in the lattice with basis
``B = Lᵀ`` and target ``t = Lᵀ c``; the basis is LLL-reduced (δ = 0.99, Lenstra–Lenstra–Lovász
1982) and the problem solved by Schnorr–Euchner depth-first enumeration, whose radius starts at
the Babai (rounded) point and shrinks with every better point. The enumeration visits every
lattice point inside the current radius, so the result is optimal (to float rounding), unless
``max_nodes`` was hit, which ``IntegerLeastSquares.complete`` reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LLL_DELTA = 0.99


@dataclass(frozen=True)
class IntegerLeastSquares:
    k: np.ndarray  # (n,) integer optimum
    value: float  # (k − c)ᵀH(k − c)
    nodes: int  # enumeration nodes visited
    complete: bool  # False if max_nodes stopped the search (then k is the best found)


def lll_reduce(B: np.ndarray, delta: float = LLL_DELTA) -> tuple[np.ndarray, np.ndarray]:
    """LLL-reduce the basis columns of B: returns (B U, U) with U unimodular (integer)."""
    B = np.array(B, dtype=float, copy=True)
    n = B.shape[1]
    U = np.eye(n)
    if n < 2:
        return B, U
    R = np.linalg.qr(B, mode="r")
    k = 1
    while k < n:
        for j in range(k - 1, -1, -1):  # size reduction keeps B = QR column by column
            q = np.round(R[j, k] / R[j, j])
            if q:
                B[:, k] -= q * B[:, j]
                U[:, k] -= q * U[:, j]
                R[:, k] -= q * R[:, j]
        if R[k, k] ** 2 + R[k - 1, k] ** 2 >= delta * R[k - 1, k - 1] ** 2:
            k += 1
        else:
            B[:, [k - 1, k]] = B[:, [k, k - 1]]
            U[:, [k - 1, k]] = U[:, [k, k - 1]]
            R = np.linalg.qr(B, mode="r")
            k = max(k - 1, 1)
    return B, U


def _enumerate(R: np.ndarray, y: np.ndarray, radius2: float, max_nodes: int
               ) -> tuple[np.ndarray | None, float, int, bool]:
    """Schnorr–Euchner: min ‖R z − y‖² over integer z, R upper triangular."""
    n = len(y)
    z = np.zeros(n)
    best: list = [None, radius2]
    nodes = [0]

    def level(i: int, partial: float) -> bool:
        """Visit the candidates of coordinate i in Schnorr–Euchner zig-zag order (their
        distances never decrease, so the first one outside the radius ends the level)."""
        c = (y[i] - R[i, i + 1:] @ z[i + 1:]) / R[i, i]
        x = np.round(c)
        s = 1.0 if c >= x else -1.0
        offset = 0
        while True:
            nodes[0] += 1
            if nodes[0] > max_nodes:
                return False
            m = (offset + 1) // 2
            cand = x + s * m if offset % 2 else x - s * m
            d = partial + (R[i, i] * (cand - c)) ** 2
            if d >= best[1]:
                return True
            z[i] = cand
            if i == 0:
                best[0], best[1] = z.copy(), d
            elif not level(i - 1, d):
                return False
            offset += 1

    done = level(n - 1, 0.0)
    return best[0], best[1], nodes[0], done


def integer_least_squares(H: np.ndarray, c: np.ndarray, max_nodes: int = 2_000_000
                          ) -> IntegerLeastSquares:
    """Exact minimiser of ``(k − c)ᵀ H (k − c)`` over integer vectors k (module docstring)."""
    H = np.asarray(H, dtype=float)
    c = np.asarray(c, dtype=float)
    n = len(c)
    if n == 0:
        return IntegerLeastSquares(np.zeros(0, dtype=np.int64), 0.0, 0, True)
    L = np.linalg.cholesky(0.5 * (H + H.T))
    Bred, U = lll_reduce(L.T)
    Q, R = np.linalg.qr(Bred)
    y = Q.T @ (L.T @ c)
    z_babai = np.zeros(n)
    for i in range(n - 1, -1, -1):
        z_babai[i] = np.round((y[i] - R[i, i + 1:] @ z_babai[i + 1:]) / R[i, i])
    r0 = float(np.sum((R @ z_babai - y) ** 2))
    radius2 = r0 * (1.0 + 1e-9) + 1e-300
    z, _, nodes, done = _enumerate(R, y, radius2, max_nodes)
    if z is None:
        z = z_babai
    k = np.rint(U @ z).astype(np.int64)
    d = k - c
    return IntegerLeastSquares(k, float(d @ H @ d), nodes, done)
