"""Exact integer least squares: ``min_{k ∈ Z^n} (k − c)ᵀ H (k − c)`` for a positive definite H.

Method: Cholesky ``H = L Lᵀ`` turns it into a closest-vector problem in the lattice with basis
``B = Lᵀ`` and target ``t = Lᵀ c``; the basis is LLL-reduced (``planner.solve.reduction``,
δ = 0.99) to ``B U = Q R`` and the problem becomes ``min_z ‖R z − y‖²`` with ``y = Qᵀ t`` and
``k = U z``. Schnorr–Euchner depth-first enumeration solves that. Its radius starts at
Babai's point improved by basis-vector descent (``planner.solve.start_point``) and shrinks with
every better leaf. The search visits every lattice point inside the current radius, so a
finished search is optimal (to float rounding).

A search stopped by its node cap or its deadline returns the best point found and a proven
lower bound on the optimum: every unvisited leaf lies below an unvisited sibling of a node on the
current path (or below the node being visited), and a subtree's values are at least its root's
partial distance, so the least such partial distance (or the best value, if smaller) bounds the
optimum from below. Values are in the units of the objective ``(k − c)ᵀH(k − c)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planner.solve.reduction import LLL_DELTA, lll
from planner.solve.start_point import babai, descend
from planner.solve.tolerances import RADIUS_RTOL

DEADLINE_CHECK_NODES = 2048  # the clock is read once per this many nodes

__all__ = ["LLL_DELTA", "IntegerLeastSquares", "integer_least_squares", "lll_reduce"]


@dataclass(frozen=True)
class IntegerLeastSquares:
    k: np.ndarray  # (n,) integer optimum (the best point found when not complete)
    value: float  # (k − c)ᵀH(k − c)
    nodes: int  # enumeration nodes visited
    complete: bool  # True: k is proven optimal; False: max_nodes or the deadline stopped it
    lower_bound: float = 0.0  # proven lower bound on the optimum value (= value when complete)
    stopped_by: str = ""  # "" (complete), "deadline" or "node cap"
    seconds: float = 0.0  # reduction and search


def lll_reduce(B: np.ndarray, delta: float = LLL_DELTA) -> tuple[np.ndarray, np.ndarray]:
    """LLL-reduce the basis columns of B: returns (B U, U) with U unimodular (integer)."""
    red = lll(B, delta)
    return red.basis, red.U


def integer_least_squares(H: np.ndarray, c: np.ndarray, max_nodes: int = 2_000_000,
                          deadline_s: float | None = None) -> IntegerLeastSquares:
    """Minimiser of ``(k − c)ᵀ H (k − c)`` over integer vectors k (module docstring), proven
    unless ``max_nodes`` nodes or ``deadline_s`` seconds (reduction included) run out."""
    t0 = time.perf_counter()
    H = np.asarray(H, dtype=float)
    c = np.asarray(c, dtype=float)
    n = len(c)
    if H.shape != (n, n):
        raise ValueError(f"H must be {n} × {n} for a target of length {n}, got {H.shape}")
    if deadline_s is not None and not deadline_s > 0:
        raise ValueError(f"deadline_s must be a positive number of seconds, got {deadline_s}")
    if n == 0:
        return IntegerLeastSquares(np.zeros(0, dtype=np.int64), 0.0, 0, True)
    # Cheapest unknowns first: LLL then starts nearer a reduced basis (half the swaps on the
    # cylinder benchmark); the permutation is undone on the result.
    order = np.argsort(np.diagonal(H), kind="stable")
    Hp = 0.5 * (H + H.T)[np.ix_(order, order)]
    try:
        L = np.linalg.cholesky(Hp)
    except np.linalg.LinAlgError:
        raise ValueError("H is not positive definite: the integer least-squares problem has "
                         "no finite optimum (a direction of zero cost)") from None
    stop_at = None if deadline_s is None else t0 + deadline_s
    red = lll(L.T, stop_at=stop_at)  # an unfinished reduction still gives a valid basis
    Q, R = np.linalg.qr(red.basis)
    y = Q.T @ (L.T @ c[order])
    search = _Search(R, y, max_nodes, stop_at)
    search.run()
    if not search.complete:  # the best leaf of an unfinished search may still descend
        search.best_z = descend(R, y, search.best_z)
    k = np.zeros(n, dtype=np.int64)
    k[order] = np.rint(red.U @ search.best_z).astype(np.int64)
    d = k - c
    value = float(d @ H @ d)
    lower = value if search.complete else min(value, search.lower_bound)
    return IntegerLeastSquares(k, value, search.nodes, search.complete, max(lower, 0.0),
                               search.stopped_by, time.perf_counter() - t0)


class _Search:
    """Schnorr–Euchner enumeration of ``min ‖R z − y‖²`` over integer z, R upper triangular.

    Levels run from n−1 (first fixed) down to 0. At each level the candidates are visited in
    zig-zag order round the level's centre, so their distances never decrease and the first one
    outside the radius ends the level."""

    def __init__(self, R: np.ndarray, y: np.ndarray, max_nodes: int, stop_at: float | None):
        diag = np.diagonal(R).copy()
        self.R, self.y = R, y
        self.n = len(y)
        self.Rn = R / diag[:, None]  # row i divided by R_ii: centres need no division
        self.yn = y / diag
        self.d2 = (diag * diag).tolist()
        self.max_nodes = max_nodes
        self.stop_at = stop_at
        self.nodes = 0
        self.complete = False
        self.stopped_by = ""
        self.best = np.inf
        self.best_z = np.zeros(self.n)
        self.lower_bound = 0.0

    def run(self) -> None:
        n, yn, d2 = self.n, self.yn.tolist(), self.d2
        rows = self.Rn.tolist()
        # Centre partial sums (as fplll keeps them): sums[i][j] = Σ_{l ≥ j} Rn[i][l] z[l] for
        # j > i. Row i is stale for j in (i, top[i]]: only levels whose z changed since row i
        # was last used are re-added, so a node costs O(1) on average, not O(n).
        sums = [[0.0] * (n + 1) for _ in range(n)]
        top = [n - 1] * n
        zl = [0.0] * n  # z as Python floats (fast scalar arithmetic)
        centre = [0.0] * n
        x0 = [0.0] * n  # the rounded centre
        sgn = [1.0] * n  # zig-zag direction: first step towards the centre's side
        step = [0] * n  # candidates visited so far at the level
        dist = [0.0] * (n + 1)  # dist[i]: partial distance of levels ≥ i
        # a point even if the clock stops the search at once, and a low first radius
        best = self._start()
        nodes = 0
        cap = self.max_nodes + 1
        check = min(DEADLINE_CHECK_NODES, cap)
        i = n - 1
        centre[i] = yn[i]
        x0[i] = zl[i] = float(round(centre[i]))
        sgn[i] = 1.0 if centre[i] >= x0[i] else -1.0
        step[i] = 0
        while True:
            nodes += 1
            if nodes >= check:  # the node cap exactly, the clock every few thousand nodes
                check = min(check + DEADLINE_CHECK_NODES, cap)
                if nodes >= cap or (self.stop_at is not None
                                    and time.perf_counter() > self.stop_at):
                    nodes -= 1  # this node was not visited
                    self.stopped_by = "node cap" if nodes >= self.max_nodes else "deadline"
                    self.lower_bound = self._frontier_bound(i, zl, centre, x0, sgn, step,
                                                            dist, best)
                    break
            diff = zl[i] - centre[i]
            d = dist[i + 1] + d2[i] * diff * diff
            if d < best:
                if i == 0:
                    if d < best * (1.0 - RADIUS_RTOL):
                        best = d
                        self.best_z = np.array(zl)
                    # the next sibling is farther than this leaf: the level is done
                else:
                    dist[i] = d
                    i -= 1
                    hi = top[i]
                    if hi < i + 1:
                        hi = i + 1  # z at level i+1 was just set
                    row, srow = rows[i], sums[i]
                    for j in range(hi, i, -1):
                        srow[j] = srow[j + 1] + row[j] * zl[j]
                    if i and top[i - 1] < hi:
                        top[i - 1] = hi  # the rows below saw none of these changes yet
                    top[i] = i
                    c = yn[i] - srow[i + 1]
                    centre[i] = c
                    x0[i] = zl[i] = float(round(c))
                    sgn[i] = 1.0 if c >= x0[i] else -1.0
                    step[i] = 0
                    continue
            # this candidate and all later ones at level i are out: back up one level
            i += 1
            if i == n:
                self.complete = True
                break
            step[i] += 1
            zl[i] = _zigzag(x0[i], sgn[i], step[i])
            if top[i - 1] < i:
                top[i - 1] = i
        self.nodes = nodes
        self.best = best

    def _start(self) -> float:
        """Babai's point improved by descent (``planner.solve.start_point``) as best_z;
        returns its distance."""
        self.best_z = descend(self.R, self.y, babai(self.R, self.y))
        r = self.R @ self.best_z - self.y
        return float(r @ r)

    def _frontier_bound(self, i: int, zl: list, centre: list, x0: list, sgn: list,
                        step: list, dist: list, best: float) -> float:
        """Least partial distance over the unvisited subtrees (module docstring)."""
        diff = zl[i] - centre[i]
        bound = dist[i + 1] + self.d2[i] * diff * diff  # the candidate about to be visited
        for j in range(i + 1, self.n):
            diff = _zigzag(x0[j], sgn[j], step[j] + 1) - centre[j]
            bound = min(bound, dist[j + 1] + self.d2[j] * diff * diff)
        return min(bound, best)


def _zigzag(x0: float, s: float, m: int) -> float:
    """The m-th candidate (m = 0, 1, …) round the centre: x0, x0+s, x0−s, x0+2s, …"""
    half = (m + 1) // 2
    return x0 + s * half if m % 2 else x0 - s * half
