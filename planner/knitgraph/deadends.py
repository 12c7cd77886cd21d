"""Dead-end stitches: a node with no wale child in a row that goes on.

A row *goes on* when at least one of its nodes has a wale child (the fabric continues above
it). A node of such a row without a child of its own is a loop nothing is knit through: in
the fabric a dropped stitch (a ladder waiting to run), and AutoKnit's scheduler refuses it. The
nodes of a row where no node has a child are the top of a tube and are bound off: they are
not dead ends. Counted by ``check_knitgraph``; the tracer's repair pass
(``planner.trace.reroute``) removes them.
"""

from __future__ import annotations

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph


def dead_ends(graph: KnitGraph, row_of: np.ndarray | None = None) -> np.ndarray:
    """Ids (ascending) of the nodes with no wale child in a row that goes on. ``row_of``:
    ``graph.row_of()`` when the caller has it already."""
    if graph.n == 0:
        return np.zeros(0, dtype=np.int64)
    rid = graph.row_of() if row_of is None else np.asarray(row_of, dtype=np.int64)
    has_child = (graph.col_out != NONE).any(axis=1)
    goes_on = np.zeros(int(rid.max()) + 1, dtype=bool)
    np.logical_or.at(goes_on, rid, has_child)
    return np.flatnonzero(~has_child & goes_on[rid]).astype(np.int64)
