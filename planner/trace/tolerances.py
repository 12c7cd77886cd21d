"""Every numerical tolerance of ``planner.trace``, named once with its units and why that size.

Units: ``P`` is the stripe period of the form being traced (``P_c`` or ``P_w``); ``P_w`` the
wale period, the unit the row relaxation solves in (``planner.trace.relax``). "relative"
means a fraction of the quantity compared. Values are 64-bit floats throughout, so rounding
of one operation is ~1e-16 relative; every tolerance below sits well above the rounding the
quantity can carry and well below any size with a knitting meaning (a stitch is 1 P).

The modules import the names from here (``from planner.trace.tolerances import …``); a test
(``tests/test_tolerances.py``) keeps bare ``1e-…`` literals out of the other modules.
"""

from __future__ import annotations

from planner.tolerances import DIVISOR_FLOOR

__all__ = [
    "ARC_SLACK", "CLEAR_MARGIN", "DIVISOR_FLOOR", "LENGTH_RTOL", "LEVEL_MARGIN", "MATCH_TOL",
    "MERGE_TOL", "MIN_CLEARANCE", "NEAR_TIE", "PARALLEL_DET", "RESIDUAL_TOL", "SCORE_TIE",
    "SEGMENT_SLACK", "SIGN_TIE",
]

# --- stripe texture (texture.py) ---
# × P: the clearance a traced level keeps from every vertex value; crossings then never sit
# on a vertex, and 1e-4 P is far below a stitch yet far above the rounding of the values.
LEVEL_MARGIN = 1e-4
# × P: the least clearance accepted on meshes too dense for LEVEL_MARGIN (see choose_level);
# still ~1e10 times the rounding of a value of order P.
MIN_CLEARANCE = 1e-6
# × P: the largest edge / face residual of the integrated texture accepted as "closed mod P";
# the integration adds O(path length) roundings, far below this.
RESIDUAL_TOL = 1e-6

# --- tracing (tracer.py) ---
# × min(P_c, P_w): two nodes of the same course and wale polyline closer than this are one
# crossing counted twice (a polyline passing through a mesh edge's end); a real pair of
# stitches is ~1 P apart.
MERGE_TOL = 1e-7
# relative (of the sum of the magnitudes summed): an orientation vote or a wale direction sign
# this close to 0 is re-summed one term at a time in Python, as a plain loop would, so the
# result does not hang on the order of a vectorised sum.
SIGN_TIE = 1e-9
# relative (of the larger distance): two candidate distances this close are a tie, settled by
# the one-by-one norms a plain ``min`` would take.
NEAR_TIE = 1e-9
# relative (of the merge tolerance): a node pair's distance in plain floats this far from the
# merge tolerance decides the merge alone (it differs from np.linalg.norm's by a few ulps, ~1e-16);
# closer, the norm itself decides, as before the floats were used.
CLEAR_MARGIN = 1e-9
# fraction of a segment (0..1): a course and a wale segment crossing this close past a
# segment's end still cross (the clip to [0, 1] follows); rounding of the 2×2 solve is ~1e-16.
SEGMENT_SLACK = 1e-12
# barycentric units squared: a 2×2 determinant at or below this is parallel segments (no
# crossing); segments of a face piece have determinants of order their lengths², ≫ 1e-18.
PARALLEL_DET = 1e-18

# --- row relaxation (relax*.py) ---
# × P_w: a traced node must lie this close to its rebuilt course polyline (the same arrays
# re-read: rounding only); anything further is a mismatch, raised, not guessed.
MATCH_TOL = 1e-6
# relative, and × P_w absolute: the rebuilt polylines' lengths must agree with the traced ones
# to this (the same segments summed: rounding only).
LENGTH_RTOL = 1e-9
# dimensionless (a sum of squared relative errors): a candidate must lower Σ rel² by more than
# this to count as better at an equal count within 10 %, so rounding of the sum cannot make
# two equal states trade places forever.
SCORE_TIE = 1e-12
# × P_w: slack of the node stage's order and end checks, so a node exactly on its gap floor
# or a row end (its traced place) is not refused for rounding of the arcs.
ARC_SLACK = 1e-12
