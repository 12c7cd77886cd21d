"""Named tolerances of S2 (``planner.s2``), each with its unit and the reason for its size.

Relative tolerances are fractions of the quantity named; absolute ones carry the unit of the
quantity they bound (mesh length units for forms and periods, the unit of h for face times).
"""

# Fraction of the period P: the fixed-integer solve's refinement stops once no row residual
# exceeds it (a round-off level far below any stripe; the factorisation's ε is relative 1e-11).
SOLVE_RESIDUAL = 1e-12

# Relative energy decrease below which a refinement move is not worth making (``refine``):
# smaller gains are round-off of the exact scores or change no stitch.
MIN_GAIN = 1e-4

# Relative energy decrease a re-inserted cancelled pair must bring (``restore``): above the
# scores' round-off (relative ~1e-11), so a pair is never re-inserted for nothing.
ACCEPT = 1e-9

# Unit of h added to half a helix's end-to-end height difference, so the "move to the other
# end's height" window is never empty when both ends sit at one height.
HEIGHT_WINDOW = 1e-12

# Smallest positive float used to keep a divisor or a scale positive (dimensionless guard, no
# tolerance: it only avoids 0/0 where the quantity is exactly 0).
TINY = 1e-300

# Phase units (radians of a unit complex number): the unit-projected inverse iteration of the
# wale phase stops when no vertex's phase moves more than this (``knoppel``).
PHASE_TOL = 1e-6

# Fraction of the connection Laplacian's largest diagonal entry added as a shift (``knoppel``):
# makes the inverse iteration's matrix non-singular without moving its lowest eigenvector.
PHASE_SHIFT = 1e-8

# Fraction of the h range: weight of the 3-D distance that breaks Reeb-distance ties between
# faces of one component (``autopair``), too small to reorder distinct Reeb distances.
REEB_TIE = 1e-3

# Mesh length units added to the largest extent of the face centroids (``bound``), so the
# coarsest grid cell of the region bound holds every face even on a flat patch.
EXTENT_PAD = 1e-12

__all__ = ["ACCEPT", "EXTENT_PAD", "HEIGHT_WINDOW", "MIN_GAIN", "PHASE_SHIFT", "PHASE_TOL",
           "REEB_TIE", "SOLVE_RESIDUAL", "TINY"]
