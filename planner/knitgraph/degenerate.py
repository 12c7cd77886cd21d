"""Knit graphs too small to knit: the cause in words, or None.

A plan whose periods are coarser than the mesh, or whose forms have no level curves (a cap
planned with S1 and no singular face at its tip: the wale form is then flat), traces into an
empty graph, a single course, or rows of one or two stitches. Each would "succeed" as a
program that knits next to nothing (a cast-on and its bind-off), so the check refuses them
(``CheckReport.degenerate``) and says why.
"""

from __future__ import annotations

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph

MIN_ROW = 3  # stitches the longest row needs: below that the periods are coarser than the mesh


def degenerate_cause(graph: KnitGraph, lengths: np.ndarray | None = None) -> str | None:
    """Why the graph cannot be knitted as fabric (empty, no stitch knit through another, or
    no row of ``MIN_ROW`` stitches), or None. ``lengths``: the row lengths of
    ``graph.row_order()`` when the caller has them already."""
    if lengths is None and graph.n:
        lengths = graph.row_order()[1]
    if graph.n == 0:
        return "the knit graph is empty (0 nodes: no course row crosses a wale)"
    if not (graph.col_out != NONE).any():
        rows = len(lengths)
        return (f"no wale links: {graph.n} node(s) in {rows} row(s), none knit through "
                "another (fewer than two rows of stitches)")
    longest = int(lengths.max())
    if longest < MIN_ROW:
        return (f"no row has {MIN_ROW} stitches (the longest has {longest}: the wale width is "
                "coarser than the mesh)")
    return None
