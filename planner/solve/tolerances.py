"""Every numerical tolerance of ``planner.solve``, named once, with its unit.

"× P" means a length relative to the form's period (mesh units); "relative" means a pure
number multiplying the quantity named.
"""

from __future__ import annotations

__all__ = ["CONFLICT_TOL", "PENALTY", "PERIOD_RTOL", "RADIUS_RTOL", "REGULARISATION",
           "SIZE_REDUCED_SLACK", "SOLVE_ATOL", "TINY", "UNIMODULAR_INTEGER_LIMIT"]

# constraint rows (planner.solve.s1, planner.solve.relaxed)
SOLVE_ATOL = 1e-13  # × P: iterative refinement of a constrained solve stops below this residual
CONFLICT_TOL = 1e-7  # × P: a row residual above this after refinement is a contradiction
PERIOD_RTOL = 1e-12  # relative to max(|P|, 1): the period passed must equal the system's

# factorisation (planner.solve.factor)
REGULARISATION = 1e-11  # relative to max diag(A W⁻¹ Aᵀ): the ε of S + εI

# exact-penalty weight for integer columns tied by dependent rows (planner.solve.s1)
PENALTY = 1e8  # relative to max diag H (per unit of the tie's largest coefficient squared)

# lattice reduction and search (planner.solve.reduction, planner.solve.lattice)
SIZE_REDUCED_SLACK = 1e-9  # relative to |R_jj|: |R_jk| ≤ (½ + this)|R_jj| counts as reduced
UNIMODULAR_INTEGER_LIMIT = 2.0**50  # transform entries must stay exact in double precision
RADIUS_RTOL = 1e-9  # relative: an equal-value point found later does not replace the first

TINY = 1e-300  # a positive floor that keeps a ratio finite when its denominator is zero
