"""Arc length of knit-graph nodes along their level-set polylines (edge lengths on the surface).

A node lies on one course and one wale polyline at parameter ``par = k + u``: part k of the
polyline (``Polyline.parts``), a fraction u ∈ [0, 1] of that part's point list, counted in the
polyline's walking direction. A part's 3-D points are its barycentric points mapped into its
face; its length is the sum of their chords, and the fraction u maps onto it by point index
(the same convention the tracer uses to compute ``par``). The arc length of a node is the length
of the earlier parts plus the walked length inside its part. The length along the surface of
an edge between two nodes of one polyline is then the difference of their arc lengths (for the
closing edge of a closed polyline: the rest of the loop). Unlike the 3-D chord it does not cut
corners where the polyline bends over a mesh edge.
"""

from __future__ import annotations

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.curves import Piece
from planner.trace.polylines import Polyline


def node_arcs(mesh: Mesh, pieces: list[Piece], lines: list[Polyline], poly: np.ndarray,
              par: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(arc length of every node along its polyline (n,), length of every polyline (L,))."""
    x = mesh.vertices[mesh.faces]
    cum: list[np.ndarray] = []  # per piece: cumulative length along its own point list
    for p in pieces:
        pts = p.bary @ x[p.face]
        cum.append(np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0),
                                                                   axis=1))]))
    starts: list[np.ndarray] = []  # per polyline: arc length where each part begins
    totals = np.zeros(len(lines))
    for li, pl in enumerate(lines):
        lens = np.array([cum[p][-1] for p, _ in pl.parts])
        starts.append(np.concatenate([[0.0], np.cumsum(lens)]))
        totals[li] = starts[-1][-1]
    arc = np.zeros(len(poly))
    for n, (li, t) in enumerate(zip(poly, par, strict=True)):
        pl = lines[int(li)]
        k = min(int(np.floor(t)), len(pl.parts) - 1)
        u = t - k
        p, rev = pl.parts[k]
        c = cum[p]
        m = len(c) - 1
        own = (1.0 - u) if rev else u  # fraction in the piece's own point order
        s = float(np.interp(own * m, np.arange(m + 1), c))
        arc[n] = starts[int(li)][k] + (c[-1] - s if rev else s)
    return arc, totals


def along(arc: np.ndarray, poly: np.ndarray, totals: np.ndarray, closed: np.ndarray,
          edges: np.ndarray) -> np.ndarray:
    """Length along the polyline of each edge (a, b) whose ends share one (NaN where they do
    not); b is after a in walking order, so a closed polyline's closing edge wraps round."""
    if len(edges) == 0:
        return np.zeros(0)
    a, b = edges[:, 0], edges[:, 1]
    same = poly[a] == poly[b]
    d = arc[b] - arc[a]
    wrap = same & (d < 0) & closed[poly[a]]
    d = np.where(wrap, d + totals[poly[a]], d)
    return np.where(same, np.abs(d), np.nan)
