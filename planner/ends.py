"""Where knitting ends on a mesh with one opening and several protrusions: their tips.

A glove knit from the cuff ends at five fingertips, a bunny at its ears, head and tail. With a
single end vertex the harmonic time function is nearly constant inside every other protrusion
(|∇h| falls by three orders of magnitude on the bunny), so the guidance ∇h/|∇h| there is noise
and S2 has to place many short rows it then cannot keep helix-free. Ending at every tip gives
each protrusion its own knitting direction.

Definition: d is the geodesic (edge-graph Dijkstra) distance from the start loops. A vertex is a
**tip** when no vertex within graph distance ``radius · max d`` of it is farther from the start
(it is the top of its own neighbourhood, not a bump on a slope) and ``d ≥ depth · max d`` (it is
not a shallow bulge near the start). Tips closer than the radius to a farther tip are dropped.
Candidates are the 1-ring maxima of d, visited farthest first, so the cost is one bounded
Dijkstra per candidate. Units: fractions of the largest distance, so the choice does not depend
on the mesh's scale.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from planner.errors import InputError
from planner.mesh.record import Mesh

RADIUS = 0.12  # × max distance: a tip is the farthest vertex within this distance of it
DEPTH = 0.3  # × max distance: shallower maxima are bulges, not protrusions


class EndTipsError(InputError):
    """No tip can be found (bad parameters, or no start loop)."""


def _edge_graph(mesh: Mesh) -> sp.csr_matrix:
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    w = np.linalg.norm(mesh.vertices[j] - mesh.vertices[i], axis=1)
    n = mesh.n_vertices
    return sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]),
                                                   np.concatenate([j, i]))), shape=(n, n))


def protrusion_tips(mesh: Mesh, start_loops: Sequence[int], radius: float = RADIUS,
                    depth: float = DEPTH) -> list[int]:
    """The tips (module docstring), farthest first; at least one (the farthest vertex)."""
    if not (0 < radius < 1) or not (0 <= depth <= 1):
        raise EndTipsError(f"end tips: radius {radius!r} must lie in (0, 1) and depth "
                           f"{depth!r} in [0, 1] (fractions of the largest distance)")
    loops = list(start_loops)
    if not loops or any(not 0 <= int(i) < len(mesh.loops) for i in loops):
        raise EndTipsError(f"end tips need the start loop(s) knitting begins at; got {loops} "
                           f"(the mesh has loops 0..{len(mesh.loops) - 1})")
    g = _edge_graph(mesh)
    src = np.concatenate([mesh.loops[int(i)].vertices for i in loops])
    d = dijkstra(g, directed=False, indices=src, min_only=True)
    far = float(np.max(d[np.isfinite(d)]))
    if far <= 0:
        raise EndTipsError("end tips: every vertex lies on the start loop(s)")
    reach = radius * far
    # 1-ring maxima: d[v] ≥ d of every neighbour (the only vertices that can be tips)
    coo = g.tocoo()
    best_nb = np.full(mesh.n_vertices, -np.inf)
    np.maximum.at(best_nb, coo.row, d[coo.col])
    cand = np.nonzero(np.isfinite(d) & (d >= best_nb) & (d >= depth * far))[0]
    tips: list[int] = []
    for v in cand[np.argsort(-d[cand], kind="stable")]:
        near = dijkstra(g, directed=False, indices=int(v), limit=reach)
        inside = np.isfinite(near)
        if tips and inside[tips].any():
            continue  # within the radius of a farther tip: the same protrusion
        if np.any(d[inside] > d[v]):
            continue  # a farther vertex close by: a bump on the way up, not the top
        tips.append(int(v))
    return tips
