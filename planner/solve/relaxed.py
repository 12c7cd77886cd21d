"""Continuous solves for strategies with many integers (S2: a free index per face).

The continuous relaxation treats every integer as real. Each integer appears in exactly one
row (``a·σ = b + P k``), so relaxing it simply drops that row and reads ``k = (a·σ − b)/P``
afterwards. To fix some integers first, use ``EqualitySystem.fix_integers`` and relax the rest.
``relaxed_factor`` factorises the kept rows once; pass it back for every solve with the same set
of free integers (new ω or new fixed values of the same columns need no new factorisation only
if the row set is unchanged, so rounding strategies should fix integers in batches).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.constraints.system import EqualitySystem
from planner.solve.factor import ConstrainedLeastSquares
from planner.solve.tolerances import SOLVE_ATOL


@dataclass(frozen=True)
class RelaxedSolution:
    sigma: np.ndarray  # (E,)
    k: np.ndarray  # (K,) real values of the free integers
    objective: float  # Σ w (σ − ω)²
    max_residual: float  # over the rows without a free integer


def fixed_rows(system: EqualitySystem) -> np.ndarray:
    """Ids of the rows that hold no free integer (those kept in the relaxation)."""
    keep = np.ones(system.n_rows, dtype=bool)
    keep[system.integer_rows] = False
    return np.nonzero(keep)[0]


def relaxed_factor(system: EqualitySystem, weights: np.ndarray) -> ConstrainedLeastSquares:
    return ConstrainedLeastSquares(system.A[fixed_rows(system)], weights)


def solve_relaxed(system: EqualitySystem, omega: np.ndarray, weights: np.ndarray,
                  factor: ConstrainedLeastSquares | None = None) -> RelaxedSolution:
    """The continuous relaxation of ``system`` (every remaining integer real)."""
    rows = fixed_rows(system)
    factor = factor or relaxed_factor(system, weights)
    if factor.n_rows != len(rows):
        raise ValueError("the factorisation belongs to a different set of free integers")
    sigma, res = factor.solve(np.asarray(omega, dtype=float), system.b[rows],
                              SOLVE_ATOL * system.period)
    r = system.integer_rows
    k = (system.A[r] @ sigma - system.b[r]) / system.period
    d = sigma - omega
    return RelaxedSolution(sigma, k, float(d @ (weights * d)),
                           float(np.abs(res).max(initial=0.0)))
