"""Dead-end stitches: a node with no wale child under fabric that goes on.

A node u without a wale child is a loop nothing is knit through. At the top edge of the fabric
that is the normal end of a wale: the loop is bound off (a tube's last row, or the stretch of a
row left outside a stack of short rows at the top, which the bind-off takes with them). It is
a **dead end** when the fabric closes over it: walking u's row, the childless stretch holding
u is bounded by nodes l and r that have children, and the row above runs from a child of l to
a child of r over the stretch (the same node, or at most one node more along the row than the
stretch is long). The tracer makes such a node where a decrease found no free stitch above
(several wales ending side by side); in the fabric it is a dropped stitch held under the rows
above, a ladder waiting to run, and AutoKnit's scheduler refuses it. Counted by
``check_knitgraph``; the tracer's repair pass (``planner.trace.reroute``) removes them.
"""

from __future__ import annotations

import numpy as np

from planner.knitgraph.graph import NONE, KnitGraph


def dead_ends(graph: KnitGraph, row_of: np.ndarray | None = None) -> np.ndarray:
    """Ids (ascending) of the dead ends (module docstring). ``row_of``: ``graph.row_of()``
    when the caller has it already (only needed where row links are not mutual)."""
    if graph.n == 0:
        return np.zeros(0, dtype=np.int64)
    has_child = (graph.col_out != NONE).any(axis=1)
    mutual = _mutual_rows(graph)
    if mutual:
        # a row is then the component of u's row links, so a covering bound found by the walk
        # lies in u's row and that row goes on: the row numbering is not needed
        suspects = np.flatnonzero(~has_child).tolist()
    else:
        rid = graph.row_of() if row_of is None else np.asarray(row_of, dtype=np.int64)
        goes_on = np.zeros(int(rid.max()) + 1, dtype=bool)
        np.logical_or.at(goes_on, rid, has_child)
        suspects = np.flatnonzero(~has_child & goes_on[rid]).tolist()
    if not suspects:
        return np.zeros(0, dtype=np.int64)
    row_in, row_out = graph.row_in.tolist(), graph.row_out.tolist()
    col_out = graph.col_out  # read at the bounds only (a list of every pair costs more)
    childless = (~has_child).tolist()
    verdict: dict[int, bool] = {}  # per childless node, once its stretch is walked
    for u in suspects:
        if u not in verdict:
            stretch, hit = _covered(u, row_in, row_out, col_out, childless)
            # (links that are not mutual: the walks both ways need not agree, so no sharing)
            verdict.update(dict.fromkeys(stretch if mutual else [u], hit))
    return np.array([u for u in suspects if verdict[u]], dtype=np.int64)


def _mutual_rows(g: KnitGraph) -> bool:
    """Whether every row link is mutual (then rows are the components of the row links)."""
    ids = np.arange(g.n)
    has_o, has_i = g.row_out != NONE, g.row_in != NONE
    return bool(np.array_equal(g.row_in[g.row_out[has_o]], ids[has_o])
                and np.array_equal(g.row_out[g.row_in[has_i]], ids[has_i]))


def _covered(u: int, row_in: list[int], row_out: list[int], col_out: np.ndarray,
             childless: list[bool]) -> tuple[list[int], bool]:
    """Whether the row above runs on over u's childless stretch (module docstring): the child
    of a bounding node nearest the stretch has a row neighbour on the stretch's side. Returns
    the stretch's nodes walked from u with the verdict: every node of the stretch reaches
    the same bounds (the nearest nodes with children, or the walk's ends), so shares it."""
    stretch = [u]
    left, right = u, u
    while childless[left] and row_in[left] not in (NONE, u):
        left = row_in[left]
        stretch.append(left)
    while childless[right] and row_out[right] not in (NONE, u):
        right = row_out[right]
        stretch.append(right)
    for bound, toward in ((left, row_out), (right, row_in)):
        mine = [c for c in col_out[bound].tolist() if c != NONE]
        near = [c for c in mine if toward[c] not in mine]  # an increase: its child nearer u
        if near and toward[near[0]] != NONE:
            return stretch, True
    return stretch, False
