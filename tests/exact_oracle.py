"""Brute-force oracle for the planner's integer problems (tests only, not product code).

The planner claims an exact optimum (S1: ``planner.solve.solve_form``; the integer least
squares ``planner.solve.integer_least_squares``) or a lower bound (``planner.s2.bound``, the
S2 report) over integers. This module finds the exact optimum independently, by enumerating
every integer point of a box that provably holds every optimum; it uses dense numpy only, no
``planner.solve`` code.

**Spinning-form problem** (``planner.constraints``):
``min_{σ, k} J = Σ_e w_e (σ_e − ω_e)²  s.t.  A σ + C k = b,  k ∈ Z^K``, w_e > 0, every integer
in one row only (``C[r_j, j] = c_j ≠ 0``; the compiler writes ``c_j = −P``).

* *Fixed k.* With ``S = A W⁻¹ Aᵀ`` and ``d(k) = b − C k − A ω`` the minimiser is
  ``σ = ω + W⁻¹ Aᵀ S⁺ d(k)``; k is feasible iff ``d(k)`` lies in the range of S (= range of A;
  rows may be dependent, e.g. Stokes ties), and then ``J(k) = d(k)ᵀ S⁺ d(k)``.
* *The quadratic in k.* ``J(k) = J₀ − 2 qᵀk + kᵀ Q k`` with ``Q = Cᵀ S⁺ C``,
  ``q = Cᵀ S⁺ d(0)``; feasibility is the linear condition ``T k = τ`` (``T = Nᵀ C``,
  ``τ = Nᵀ d(0)``, N a basis of the null space of S). On the affine set ``T k = τ`` the
  continuous minimum J* is at k̂, and every feasible k is ``k̂ + Z y`` (Z a basis of the null
  space of T) with ``J(k) − J* = yᵀ (ZᵀQZ) y``.
* *Box.* Let U be the energy of any feasible integer point (so U ≥ the integer optimum ≥ J*).
  An optimal k has ``yᵀ (ZᵀQZ) y ≤ U − J*``, and by Cauchy–Schwarz in that inner product
  ``|k_i − k̂_i| ≤ √((U − J*) (Z (ZᵀQZ)⁻¹ Zᵀ)_ii)``. Every optimum lies in that box, so the
  box's minimum is the optimum (the radius gets a 1e-9 relative slack against rounding). U is
  the least energy among the feasible candidates tried (k = 0, k̂ rounded, and any the caller
  passes, e.g. the product's own answer: a wrong answer only widens the box, it cannot shrink
  it below an optimum).

**Integer least squares** ``min_{k ∈ Z^n} (k − c)ᵀ H (k − c)``, H positive definite: with U the
value at ``round(c)``, every point with value ≤ U has ``|k_i − c_i| ≤ √(U (H⁻¹)_ii)``
(Cauchy–Schwarz in the H inner product), so that box holds every optimum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_POINTS = 3_000_000  # a larger box means the instance is too big for a unit test
CHUNK = 20_000  # box points evaluated at once


@dataclass(frozen=True)
class Optimum:
    value: float  # the exact minimum
    k: np.ndarray  # (K,) a minimiser
    unique: bool  # no other box point within 1e-9 (relative) of the minimum
    points: int  # box points enumerated
    feasible: int  # of those, the feasible ones
    upper: float  # U used for the box


@dataclass
class SystemOracle:
    """The fixed-k energy and the box of one compiled system (module docstring)."""

    A: np.ndarray
    C: np.ndarray
    b: np.ndarray
    omega: np.ndarray
    w: np.ndarray
    tol: float  # feasibility tolerance on d(k) outside range(S)

    @classmethod
    def of(cls, system, omega: np.ndarray, weights: np.ndarray,
           rows: np.ndarray | None = None) -> SystemOracle:
        """From an ``EqualitySystem`` (only its public A, C, b and period are read); ``rows``
        (m, E): more rows ``rows · σ = 0`` with no integer (e.g. S2's helix cycles)."""
        A = np.asarray(system.A.toarray(), dtype=float)
        C = np.asarray(system.C.toarray(), dtype=float)
        b = np.asarray(system.b, dtype=float)
        if rows is not None and len(rows):
            A = np.vstack([A, rows])
            C = np.vstack([C, np.zeros((len(rows), C.shape[1]))])
            b = np.r_[b, np.zeros(len(rows))]
        w = np.asarray(weights, dtype=float)
        if np.any(w <= 0):
            raise ValueError("the oracle needs positive weights")
        if C.shape[1] and not np.all(np.count_nonzero(C, axis=0) == 1):
            raise ValueError("every integer must appear in exactly one row for the box bound")
        return cls(A, C, b, np.asarray(omega, dtype=float), w, 1e-7 * system.period)

    def __post_init__(self) -> None:
        S = self.A @ (self.A.T / self.w[:, None])
        vals, vecs = np.linalg.eigh(0.5 * (S + S.T))
        keep = vals > 1e-10 * max(vals.max(initial=0.0), 1e-300)
        self._pinv = (vecs[:, keep] / vals[keep]) @ vecs[:, keep].T
        self._null = vecs[:, ~keep]  # d(k) must have no part here
        self._d0 = self.b - self.A @ self.omega
        # J(k) = J₀ − 2qᵀk + kᵀQk, feasible iff T k = τ (module docstring)
        self._Q = self.C.T @ self._pinv @ self.C
        self._q = self.C.T @ self._pinv @ self._d0
        self._J0 = float(self._d0 @ self._pinv @ self._d0)
        self._T = self._null.T @ self.C
        self._tau = self._null.T @ self._d0

    def energies(self, ks: np.ndarray, check: bool = True) -> np.ndarray:
        """J(k) for each row of ks (N, K); +inf where k is infeasible (unless not
        ``check``: then ``d(k)ᵀ S⁺ d(k)`` for any, e.g. real, k)."""
        ks = np.asarray(ks, dtype=float)
        J = self._J0 - 2.0 * ks @ self._q + np.einsum("nk,nk->n", ks @ self._Q, ks)
        if not check:
            return J
        off = np.abs(ks @ self._T.T - self._tau).max(axis=1, initial=0.0)
        return np.where(off <= self.tol, J, np.inf)

    def continuous(self, fixed: dict[int, int]) -> tuple[np.ndarray, float, np.ndarray]:
        """(k̂, J*, Z (ZᵀQZ)⁻¹ Zᵀ) of the module docstring; ``fixed`` columns are held at
        their value (one more row of T each)."""
        K = self.C.shape[1]
        Q, q = self._Q, self._q
        T = np.vstack([self._T, np.eye(K)[list(fixed)]])
        tau = np.r_[self._tau, list(fixed.values())]
        m = len(T)
        # k̂: min kᵀQk − 2qᵀk on T k = τ (KKT; least squares for dependent rows of T)
        kkt = np.block([[Q, T.T], [T, np.zeros((m, m))]])
        k_hat = np.linalg.lstsq(kkt, np.r_[q, tau], rcond=None)[0][:K]
        J_star = float(self.energies(k_hat[None, :], check=False)[0])
        _, sv, vt = np.linalg.svd(T) if m else (None, np.zeros(0), np.eye(K))
        Z = vt[int(np.sum(sv > 1e-9 * max(sv.max(initial=0.0), 1.0))):].T
        M = Z.T @ Q @ Z
        if len(M):
            ev = np.linalg.eigvalsh(0.5 * (M + M.T))
            if ev.min() <= 1e-12 * max(ev.max(), 1e-300):
                raise ValueError("the energy is flat along a feasible direction: no finite box")
        G = Z @ np.linalg.solve(M, Z.T) if len(M) else np.zeros((K, K))
        return k_hat, J_star, G

    def box(self, upper: float, fixed: dict[int, int]) -> list[np.ndarray]:
        """The integer range of every integer column (module docstring)."""
        k_hat, J_star, G = self.continuous(fixed)
        gap = max(upper - J_star, 0.0) * (1 + 1e-9) + 1e-12 * max(abs(upper), 1e-300)
        half = np.sqrt(gap * np.clip(np.diag(G), 0.0, None))
        return [np.arange(np.ceil(c - h - 1e-9), np.floor(c + h + 1e-9) + 1).astype(np.int64)
                for c, h in zip(k_hat, half, strict=True)]


def exact_optimum(system, omega: np.ndarray, weights: np.ndarray,
                  candidates: list[np.ndarray] = (), fixed: dict[int, int] | None = None,
                  rows: np.ndarray | None = None) -> Optimum:
    """The exact minimum of the spinning-form problem of ``system`` by enumeration over the
    provable box (module docstring). ``candidates``: extra integer vectors whose energies may
    tighten U. ``fixed`` {column: value}: those integers held at the value (the minimum over
    the others). ``rows``: more rows ``rows · σ = 0`` (``SystemOracle.of``)."""
    orc = SystemOracle.of(system, omega, weights, rows)
    K = orc.C.shape[1]
    fixed = dict(fixed or {})
    tries = [np.zeros(K, dtype=np.int64), np.rint(orc.continuous(fixed)[0]).astype(np.int64),
             *[np.array(c, dtype=np.int64) for c in candidates]]
    for t in tries:
        for j, v in fixed.items():
            t[j] = v
    energies = orc.energies(np.array(tries).reshape(len(tries), K))
    upper = float(energies.min())
    if not np.isfinite(upper):
        raise ValueError("no feasible candidate to bound the box: pass one")
    ranges = orc.box(upper, fixed)
    for j, v in fixed.items():  # held: exactly its value (k̂ has it only to rounding)
        ranges[j] = np.array([v], dtype=np.int64)
    best = tries[int(np.argmin(energies))]
    if not all(len(r) and r[0] <= v <= r[-1] for v, r in zip(best, ranges, strict=True)):
        # the box must hold the point that bounds it; if rounding lost it, refuse
        raise ValueError("the box misses the candidate that bounds it (ill-conditioned)")
    return _enumerate(orc.energies, ranges, upper)


def exact_closest(H: np.ndarray, c: np.ndarray) -> Optimum:
    """The exact ``min_k (k − c)ᵀ H (k − c)`` over integer k (module docstring)."""
    H, c = np.asarray(H, dtype=float), np.asarray(c, dtype=float)
    d0 = np.rint(c) - c
    upper = float(d0 @ H @ d0)
    half = np.sqrt(upper * (1 + 1e-9) * np.diag(np.linalg.inv(H)))
    ranges = [np.arange(np.ceil(ci - h - 1e-9), np.floor(ci + h + 1e-9) + 1).astype(np.int64)
              for ci, h in zip(c, half, strict=True)]

    def values(ks: np.ndarray) -> np.ndarray:
        d = ks - c
        return np.einsum("ni,ij,nj->n", d, H, d)

    return _enumerate(values, ranges, upper)


def _enumerate(values, ranges: list[np.ndarray], upper: float) -> Optimum:
    sizes = [len(r) for r in ranges]
    points = math.prod(sizes)  # a Python int: no overflow for a huge box
    if points > MAX_POINTS:
        raise ValueError(f"box of {points} points (ranges {sizes}): instance too big")
    best, best_k, count, second = np.inf, None, 0, np.inf
    lows = np.array([r[0] for r in ranges], dtype=np.int64) if ranges else np.zeros(0, np.int64)
    for start in range(0, points, CHUNK):
        idx = np.arange(start, min(start + CHUNK, points))
        digits = np.unravel_index(idx, sizes) if ranges else ()
        chunk = (np.column_stack(digits) if ranges else np.zeros((len(idx), 0), np.int64)) + lows
        v = values(chunk)
        count += int(np.isfinite(v).sum())
        for i in np.argsort(v)[:2].tolist():  # the chunk's two best
            if v[i] < best:
                best, second, best_k = float(v[i]), best, chunk[i].copy()
            elif v[i] < second:
                second = float(v[i])
    if best_k is None or not np.isfinite(best):
        raise ValueError("no feasible point in the box")
    unique = second > best + 1e-9 * max(abs(best), 1e-12)
    return Optimum(best, best_k, bool(unique), points, count, upper)
