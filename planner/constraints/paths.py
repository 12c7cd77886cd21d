"""Edge paths for path-integral constraints (shortest paths on edge lengths).

An edge path is a vertex sequence ``v0, v1, …`` whose consecutive vertices share an edge; its
integral is ``Σ ±σ_e`` (+ where the step runs along the canonical edge i→j, i < j). Vertices a
user lists that are not neighbours are joined by the Dijkstra shortest path on edge lengths.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from planner.constraints.tolerances import PATH_LENGTH_FLOOR
from planner.mesh.record import Mesh


class PathFinder:
    """Shortest edge paths on one mesh (the length graph is built once)."""

    def __init__(self, mesh: Mesh):
        self.mesh = mesh
        x = mesh.vertices
        i, j = mesh.edges[:, 0], mesh.edges[:, 1]
        length = np.maximum(np.linalg.norm(x[j] - x[i], axis=1), PATH_LENGTH_FLOOR)
        n = mesh.n_vertices
        self.graph = sp.csr_matrix((np.r_[length, length], (np.r_[i, j], np.r_[j, i])),
                                   shape=(n, n))

    def between(self, a: int, b: int) -> list[int]:
        """Vertices of a shortest edge path a → b (both ends included)."""
        if a == b:
            return [a]
        _, pred = dijkstra(self.graph, indices=a, return_predecessors=True)
        return _unwind(pred, a, b)

    def between_sets(self, sources: Sequence[int], targets: Sequence[int]) -> list[int]:
        """A shortest edge path from any source vertex to the nearest target vertex."""
        dist, pred, _ = dijkstra(self.graph, indices=list(sources), min_only=True,
                                 return_predecessors=True)
        t = int(np.asarray(targets)[np.argmin(dist[np.asarray(targets)])])
        if not np.isfinite(dist[t]):
            raise ValueError("no edge path between the two vertex sets")
        path = [t]
        src = set(int(s) for s in sources)
        while path[-1] not in src:
            path.append(int(pred[path[-1]]))
        return path[::-1]

    def through(self, vertices: Sequence[int], closed: bool = False) -> list[int]:
        """Join a vertex list by edges, filling gaps with shortest paths."""
        vs = [int(v) for v in vertices]
        if closed and vs[0] != vs[-1]:
            vs.append(vs[0])
        out = [vs[0]]
        for a, b in zip(vs[:-1], vs[1:], strict=True):
            if a == b:
                continue
            try:
                self.mesh.edge_id(a, b)
                out.append(b)
            except KeyError:
                out.extend(self.between(a, b)[1:])
        return out


def _unwind(pred: np.ndarray, a: int, b: int) -> list[int]:
    if pred[b] < 0:
        raise ValueError(f"no edge path from vertex {a} to vertex {b}")
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    return path[::-1]


def edge_path_row(mesh: Mesh, vertices: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """(edge ids, ±1) of the integral along consecutive, adjacent vertices."""
    ids, signs = [], []
    for a, b in zip(vertices[:-1], vertices[1:], strict=True):
        e, s = mesh.edge_id(int(a), int(b))
        ids.append(e)
        signs.append(float(s))
    return np.array(ids, dtype=np.int64), np.array(signs)
