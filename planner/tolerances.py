"""Every numerical tolerance of the planner's top-level modules (``dec``, ``guidance``,
``pipeline``), named once with its units and why that size; plus ``DIVISOR_FLOOR``, the one
guard every package shares.

Each sub-package names its own in its ``tolerances.py`` (``planner.trace.tolerances``,
``planner.mesh.tolerances``, …). Values are 64-bit floats: one operation rounds at ~1e-16
relative, and every tolerance sits well above the rounding its quantity can carry. A test
(``tests/test_tolerances.py``) keeps bare ``1e-…`` literals out of every other module.
"""

from __future__ import annotations

__all__ = ["CLOSURE_TOL", "DIVISOR_FLOOR", "GRADIENT_FLOOR", "INTEGRALITY_TOL", "WEIGHT_FLOOR"]

# Same units as the divisor: the least value a length, area or norm is divided by, so that a
# degenerate one (0) gives a finite 0 / tiny instead of a NaN. Near the smallest normal float
# (2.2e-308) but with room, so any real value (≫ 1e-300 in every unit the planner uses) is
# divided by exactly itself.
DIVISOR_FLOOR = 1e-300

# dec: cotan weights (dimensionless, ½ Σ cot θ) are clamped below at this in the energy norm;
# obtuse triangles make the raw weight 0 or negative (an indefinite energy), and 1e-3 is far
# below the weight of a fair triangle (~0.5 to 1) so it only steadies the bad ones.
WEIGHT_FLOOR = 1e-3

# guidance: relative (of the median |∇h| over the faces): a face whose gradient is this small
# is flat, with no course direction; a real gradient on a fair mesh is within a few decades
# of the median, far above 1e-8.
GRADIENT_FLOOR = 1e-8

# pipeline: periods (|d1σ / P − k|): the largest deviation from an integer stripe index
# accepted in forms.npz; the solve meets its integers to rounding, far below this, while a
# form that is not integral misses by a sizeable fraction of a period.
INTEGRALITY_TOL = 1e-9
# pipeline: periods: the largest edge mismatch of the integrated stripe texture accepted
# before tracing; the same size as the texture's own residual check
# (``planner.trace.tolerances.RESIDUAL_TOL``, × P).
CLOSURE_TOL = 1e-6
