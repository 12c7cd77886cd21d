"""Every numerical tolerance of ``planner.knitgraph``, named once with its units and why that
size. (``stats.TOLERANCE``, the 10 % an edge may differ from its target length, is a knitting
criterion, not a numerical tolerance: it stays with the statistics it defines.)
"""

from __future__ import annotations

from planner.tolerances import DIVISOR_FLOOR

__all__ = ["DIVISOR_FLOOR", "MIN_SPAN"]

# model units (mm): the least extent a picture is scaled to, so a graph of one node (zero
# extent) still gets a finite scale; any real graph spans millimetres.
MIN_SPAN = 1e-12
