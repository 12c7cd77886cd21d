"""Every numerical tolerance of ``planner.mesh``, named once with its units and why that size.

Units: model units are millimetres (``planner.mesh.load``); tolerances relative to the
bounding-box diagonal ``D`` make the checks independent of the mesh's size and of ``scale``.
"""

from __future__ import annotations

from planner.tolerances import DIVISOR_FLOOR

__all__ = ["AREA_TOLERANCE", "DIVISOR_FLOOR", "MERGE_TOLERANCE"]

# × D²: a face whose area is at or below this is degenerate (``validate``); even a mesh of
# 1e6 fair faces has faces of ~1e-6 D², while the rounding of a cross product of coordinates
# of size D is ~1e-16 D².
AREA_TOLERANCE = 1e-14
# × D: vertices closer than this are one (``load``: seams split by a reader, STL's per-face
# copies, which are equal or differ by the rounding of the printed digits), while distinct
# vertices of any mesh fine enough to knit are many orders of magnitude further apart.
MERGE_TOLERANCE = 1e-9
