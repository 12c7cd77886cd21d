"""The knit graph: stitches as nodes, course (row) links and directed wale (column) links.

``graph`` holds the record, ``textio`` the 10-column text layout that AutoKnit's tracer reads
(``id x y z row_in row_out col_in0 col_in1 col_out0 col_out1``).
"""

from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitgraph.textio import parse_knitgraph, read_knitgraph, write_knitgraph

__all__ = ["NONE", "KnitGraph", "parse_knitgraph", "read_knitgraph", "write_knitgraph"]
