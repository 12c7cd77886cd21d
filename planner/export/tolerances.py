"""Every numerical tolerance of ``planner.export``, named once with its units and why that
size. Rendering (``render``) works in pixels of the output picture and in the barycentric
coordinates of a projected triangle (dimensionless).
"""

from __future__ import annotations

from planner.tolerances import DIVISOR_FLOOR

__all__ = ["DEGENERATE_AREA", "DIVISOR_FLOOR", "EDGE_SLACK"]

# pixels²: a projected triangle whose doubled signed area is at or below this is seen edge-on
# and covers no pixel centre; any visible triangle has an area of order a pixel or more.
DEGENERATE_AREA = 1e-12
# barycentric: a pixel centre this far outside a triangle still belongs to it, so a centre on
# an edge shared by two triangles is drawn (rounding could otherwise leave a crack).
EDGE_SLACK = 1e-9
