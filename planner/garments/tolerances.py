"""Every numerical tolerance of ``planner.garments``, named once with its units and why that
size. Lengths are millimetres (``builder``); directions are unit vectors.
"""

from __future__ import annotations

__all__ = ["MIN_RADIUS", "PARALLEL_SINE", "STRAIGHT_BEND", "TURN_FLOOR"]

# dimensionless (|t0 × t1| of unit tangents, the sine of the angle between them): tangents
# closer than this to parallel need no transport of the frame; a real bend of a centreline
# step is ≫ 1e-12 rad.
PARALLEL_SINE = 1e-12
# mm: the least semi-axis of a split child's ellipse, so a ring collapsed to a line still
# has a positive size; garments measure tens of millimetres across.
MIN_RADIUS = 1e-3
# radians: a centreline that bends by less than this is straight (its radius length / bend
# would be astronomically large).
STRAIGHT_BEND = 1e-9
# mm per mm of unit vector: a turn direction whose part across the centreline is shorter than
# this is along the centreline, with no plane to turn in (straight, too).
TURN_FLOOR = 1e-12
