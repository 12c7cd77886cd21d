"""LLL lattice basis reduction with Gram–Schmidt data updated in place.

Conventions: a basis is the columns ``b_0 … b_{n−1}`` of a real matrix B (m × n, rank n); the
lattice is ``{B z : z ∈ Z^n}``. Gram–Schmidt data are kept as the R factor of ``B = Q R``
(upper triangular, ``|R_jj| = ‖b*_j‖``, ``μ_jk = R_jk / R_jj``). A basis is LLL-reduced with
parameter δ (Lenstra–Lenstra–Lovász 1982) when

* size-reduced: ``|R_jk| ≤ ½ |R_jj|`` for all j < k, and
* Lovász: ``R_kk² + R_{k−1,k}² ≥ δ R_{k−1,k−1}²`` for all k ≥ 1.

Method: one QR at the start. Size reduction of column k subtracts integer multiples of
earlier columns from R's column k (only the entries above the pivot change). A swap of columns
k−1 and k leaves R upper triangular except for the entry (k, k−1), which one Givens rotation of
rows k−1, k removes: O(n) per swap, O(n·k) per size reduction, no QR per swap. R is stored
transposed (a basis vector per contiguous row). At the end R is recomputed from ``B U`` and the
conditions checked; if rounding drift broke one, the pass runs again from the fresh R.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planner.solve.tolerances import SIZE_REDUCED_SLACK, UNIMODULAR_INTEGER_LIMIT

LLL_DELTA = 0.99
MAX_PASSES = 4  # LLL passes (each ends with a fresh R) before precision is declared lost
CLOCK_STEPS = 64  # the clock is read once per this many steps when there is a stop time
MAX_SWAPS_PER_N2 = 200  # × n² swaps per pass: far above what a double-precision basis needs


@dataclass(frozen=True)
class ReducedBasis:
    """An LLL-reduced basis ``B U`` of the lattice spanned by B and its Gram–Schmidt factor."""

    basis: np.ndarray  # (m, n) = B U
    U: np.ndarray  # (n, n) unimodular, integer-valued float64 (exact below 2^53)
    R: np.ndarray  # (n, n) upper triangular with basis = Q R, Q orthonormal columns
    swaps: int
    reduced: bool = True  # False when stop_at ended the reduction first


def lll(B: np.ndarray, delta: float = LLL_DELTA, stop_at: float | None = None) -> ReducedBasis:
    """LLL-reduce the columns of B (module docstring); B must have full column rank. At
    ``time.perf_counter() > stop_at`` it stops early: the basis is still a basis of the same
    lattice, only ``reduced`` is False."""
    B = np.array(B, dtype=float, copy=True)
    if B.ndim != 2 or B.shape[0] < B.shape[1]:
        raise ValueError(f"lll needs an m × n basis with m ≥ n, got shape {B.shape}")
    if not 0.25 < delta < 1.0:
        raise ValueError(f"LLL δ must lie in (1/4, 1), got {delta}")
    n = B.shape[1]
    # Rows of T = Rᵀ and of V = Uᵀ are the basis columns: contiguous in memory.
    V = np.eye(n)
    T = _r_factor(B).T.copy()
    swaps = 0
    reduced = False
    for _ in range(MAX_PASSES):
        done, count = _lll_pass(T, V, delta, MAX_SWAPS_PER_N2 * n * n, stop_at)
        swaps += count
        basis = B @ V.T
        T = _r_factor(basis).T.copy()
        reduced = _is_reduced(T, delta)  # rounding drift over many swaps is caught here
        if reduced or not done:
            break
    else:
        raise ArithmeticError(f"LLL did not converge in double precision after {swaps} swaps "
                              f"({MAX_PASSES} passes): the basis is too badly conditioned")
    if n and np.abs(V).max() > UNIMODULAR_INTEGER_LIMIT:
        raise ArithmeticError("LLL transform entries exceed 2^50; the basis is too badly "
                              "conditioned for double precision")
    return ReducedBasis(basis, V.T.copy(), T.T.copy(), swaps, reduced)


def _lll_pass(T: np.ndarray, V: np.ndarray, delta: float, max_swaps: int,
              stop_at: float | None) -> tuple[bool, int]:
    """One LLL pass on R's transpose T; (finished, swaps). Stops at ``stop_at``."""
    n = len(T)
    swaps = steps = 0
    k = 1
    while k < n and swaps < max_swaps:
        steps += 1
        if stop_at is not None and steps % CLOCK_STEPS == 0 and time.perf_counter() > stop_at:
            return False, swaps
        _size_reduce(T, V, k)
        a, b, c = T[k - 1, k - 1], T[k, k - 1], T[k, k]
        if c * c + b * b >= delta * a * a:
            k += 1
            continue
        _swap_rows(T, k)
        _swap_rows(V, k)
        _givens(T, k - 1)
        swaps += 1
        k = max(k - 1, 1)
    return k >= n, swaps


def _is_reduced(T: np.ndarray, delta: float) -> bool:
    d = np.abs(np.diagonal(T))
    lower = np.tril(T, -1)
    if np.any(np.abs(lower) > (0.5 + SIZE_REDUCED_SLACK) * d[None, :]):
        return False
    sub = np.diagonal(T, -1)
    return bool(np.all(d[1:] ** 2 + sub**2 >= delta * d[:-1] ** 2 * (1 - SIZE_REDUCED_SLACK)))


def _r_factor(B: np.ndarray) -> np.ndarray:
    R = np.linalg.qr(B, mode="r")
    return np.array(R[: B.shape[1]], copy=True)


def _swap_rows(X: np.ndarray, k: int) -> None:
    row = X[k - 1].copy()
    X[k - 1] = X[k]
    X[k] = row


def _size_reduce(T: np.ndarray, V: np.ndarray, k: int) -> None:
    """Make basis vector k size-reduced against 0…k−1, from the highest index down (each
    step only changes entries below it, so one vectorised test finds the next one to fix)."""
    row = T[k]
    diag = np.abs(np.diagonal(T)[:k])
    top = k
    while top > 0:
        over = np.flatnonzero(np.abs(row[:top]) > (0.5 + SIZE_REDUCED_SLACK) * diag[:top])
        if not len(over):
            return
        j = int(over[-1])
        q = round(row[j] / T[j, j])
        row[: j + 1] -= q * T[j, : j + 1]
        V[k] -= q * V[j]
        top = j


def _givens(T: np.ndarray, i: int) -> None:
    """Zero T[i, i+1] (R[i+1, i] after a swap) by rotating columns i and i+1 of T."""
    a, b = T[i, i], T[i, i + 1]
    r = np.hypot(a, b)
    if r == 0.0:
        return
    c, s = a / r, b / r
    left, right = T[i:, i].copy(), T[i:, i + 1].copy()
    T[i:, i] = c * left + s * right
    T[i:, i + 1] = -s * left + c * right
    T[i, i + 1] = 0.0
