"""Every numerical tolerance of ``planner.constraints``, named once with its units and why
that size.

Units: barycentric coordinates are dimensionless fractions of a face (0..1, summing to 1);
path coefficients are the signed edge weights of a constraint row (±1 per edge walked,
barycentric fractions at the ends); lengths are model units (mm).
"""

from __future__ import annotations

__all__ = ["BARYCENTRE_TOL", "BARY_SUM_TOL", "BARY_TOL", "NEGATIVE_BARY_SLACK",
           "PATH_LENGTH_FLOOR", "ZERO_COEFFICIENT"]

# barycentric: a coordinate above this counts as a corner the point leans on (``support``:
# vertex, edge or interior point); points snapped to an edge or a vertex have exact zeros or
# rounding (~1e-16), a real interior weight is far above 1e-12.
BARY_TOL = 1e-12
# barycentric: a point within this of (⅓, ⅓, ⅓) in every coordinate is the face's barycentre,
# where a singularity's cycle coefficients take their symmetric form; ⅓ printed to 9 digits
# (0.333333333) misses by 3.3e-10, inside it.
BARYCENTRE_TOL = 1e-9
# barycentric: a user coordinate may be this far below 0 (rounding of a computed point) and
# still count as ≥ 0.
NEGATIVE_BARY_SLACK = 1e-12
# barycentric: the coordinates a user gives must sum to 1 within this: three printed to 7
# digits miss by at most 1.5e-7, while a point that misses by more is a typing error.
BARY_SUM_TOL = 1e-6
# path coefficients: a row whose summed coefficient on every edge is at or below this says
# nothing (its path closed on itself); real coefficients are ±1 or barycentric fractions.
ZERO_COEFFICIENT = 1e-12
# mm: an edge's length in the shortest-path graph is at least this, so a zero-length edge
# keeps a positive weight (a zero would drop out of the sparse graph and break the path).
PATH_LENGTH_FLOOR = 1e-300
