"""The mesh record every planner stage works on.

Conventions (the whole planner uses these; ``planner.dec`` builds its operators from them):

* ``faces[f] = (v0, v1, v2)`` run counter-clockwise about the outward normal
  ``N_f ∝ (x1 − x0) × (x2 − x0)``.
* Each undirected edge has the canonical orientation ``edges[e] = (i, j)`` with ``i < j``; edge ids
  are sorted by ``(i, j)``, so they are stable for a given face list. A 1-form ``σ`` is an ``(E,)``
  array with ``σ(i→j) = σ[e]`` and ``σ(j→i) = −σ[e]``.
* ``face_edges[f, m]`` is the edge from corner m to corner m+1 (m+1 taken mod 3) and
  ``face_signs[f, m]`` is +1 where that edge's canonical orientation agrees with the face cycle,
  −1 otherwise, so ``(d1 σ)_f = Σ_m face_signs[f, m] σ[face_edges[f, m]]``.
* ``edge_faces[e] = (f_left, f_right)``: the face whose cycle runs i→j (left of the edge, seen
  from outside) and the face whose cycle runs j→i; −1 where there is none (boundary).
* Boundary loops run in the **induced orientation** (the surface on the left seen from outside, as
  in each boundary edge's only face), so Stokes reads ``Σ_f (d1 σ)_f = Σ_loops ∮ σ``. Loop ids are
  ordered by the smallest vertex id on the loop, so they are stable for a given file.

``build_mesh`` assumes an edge-manifold, consistently oriented triangle mesh; ``planner.mesh.
validate`` checks that (with specific errors) before a mesh from a file gets here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.mesh.tolerances import DIVISOR_FLOOR


@dataclass(frozen=True)
class BoundaryLoop:
    """One boundary loop in the induced orientation."""

    id: int
    vertices: np.ndarray  # (n,) vertex ids in loop order (first vertex not repeated)
    edges: np.ndarray  # (n,) edge ids; edge m joins vertices[m] → vertices[m+1]
    signs: np.ndarray  # (n,) +1 where the canonical edge runs along the loop, −1 against
    length: float
    centroid: np.ndarray  # (3,)

    def integral(self, form: np.ndarray) -> float:
        """∮ form along the loop in its induced orientation."""
        return float(np.dot(self.signs, form[self.edges]))


@dataclass
class Mesh:
    vertices: np.ndarray  # (V, 3) float
    faces: np.ndarray  # (F, 3) int, CCW about the outward normal
    edges: np.ndarray  # (E, 2) int, edges[e, 0] < edges[e, 1]
    face_edges: np.ndarray  # (F, 3) int
    face_signs: np.ndarray  # (F, 3) int8 (±1)
    edge_faces: np.ndarray  # (E, 2) int, −1 for none
    loops: list[BoundaryLoop] = field(default_factory=list)

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def boundary_edges(self) -> np.ndarray:
        """Ids of edges with one face."""
        return np.nonzero((self.edge_faces < 0).any(axis=1))[0]

    def edge_id(self, i: int, j: int) -> tuple[int, int]:
        """(edge id, sign) of the directed edge i→j; sign −1 if it runs against the canonical one.
        Raises KeyError if i and j are not joined by an edge."""
        a, b = (i, j) if i < j else (j, i)
        lo = np.searchsorted(self.edges[:, 0], a, side="left")
        hi = np.searchsorted(self.edges[:, 0], a, side="right")
        k = lo + np.searchsorted(self.edges[lo:hi, 1], b)
        if k >= hi or self.edges[k, 1] != b:
            raise KeyError(f"vertices {i} and {j} are not joined by an edge")
        return int(k), (1 if i < j else -1)


def build_mesh(vertices: np.ndarray, faces: np.ndarray) -> Mesh:
    """Build the connectivity of a manifold, consistently oriented triangle mesh."""
    V = np.ascontiguousarray(vertices, dtype=float).reshape(-1, 3)
    F = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    nF = len(F)
    tails = F.reshape(-1)  # corner m of face f at index 3f+m
    heads = F[:, [1, 2, 0]].reshape(-1)
    lo = np.minimum(tails, heads)
    hi = np.maximum(tails, heads)
    keys = lo * (len(V) + 1) + hi
    uniq, inverse = np.unique(keys, return_inverse=True)
    edges = np.column_stack([uniq // (len(V) + 1), uniq % (len(V) + 1)]).astype(np.int64)
    face_edges = inverse.reshape(nF, 3).astype(np.int64)
    face_signs = np.where(tails < heads, 1, -1).astype(np.int8).reshape(nF, 3)
    edge_faces = np.full((len(edges), 2), -1, dtype=np.int64)
    face_of_corner = np.repeat(np.arange(nF), 3)
    side = np.where(face_signs.reshape(-1) > 0, 0, 1)
    if np.any(np.bincount(inverse * 2 + side, minlength=2 * len(edges)) > 1):
        raise ValueError("an edge is used twice in the same direction: the mesh is not "
                         "edge-manifold or not consistently oriented (run planner.mesh.validate)")
    edge_faces[inverse, side] = face_of_corner
    mesh = Mesh(V, F, edges, face_edges, face_signs, edge_faces)
    mesh.loops = _boundary_loops(mesh, tails, heads, inverse)
    return mesh


def _boundary_loops(mesh: Mesh, tails: np.ndarray, heads: np.ndarray, inverse: np.ndarray
                    ) -> list[BoundaryLoop]:
    on_boundary = (mesh.edge_faces[inverse] < 0).any(axis=1)
    nxt: dict[int, int] = {}
    for t, h in zip(tails[on_boundary], heads[on_boundary], strict=True):
        if int(t) in nxt:
            raise ValueError(f"vertex {int(t)} starts two boundary edges: the boundary is not "
                             "a set of simple loops (run planner.mesh.validate)")
        nxt[int(t)] = int(h)
    loops = []
    seen: set[int] = set()
    for start in sorted(nxt):
        if start in seen:
            continue
        verts = [start]
        seen.add(start)
        v = nxt[start]
        while v != start:
            verts.append(v)
            seen.add(v)
            v = nxt[v]
        vs = np.array(verts, dtype=np.int64)
        ws = np.roll(vs, -1)
        ids_signs = [mesh.edge_id(int(a), int(b)) for a, b in zip(vs, ws, strict=True)]
        eids = np.array([e for e, _ in ids_signs], dtype=np.int64)
        signs = np.array([s for _, s in ids_signs], dtype=np.int8)
        seg = mesh.vertices[ws] - mesh.vertices[vs]
        lengths = np.linalg.norm(seg, axis=1)
        mid = 0.5 * (mesh.vertices[ws] + mesh.vertices[vs])
        centroid = (mid * lengths[:, None]).sum(0) / max(lengths.sum(), DIVISOR_FLOOR)
        loops.append(BoundaryLoop(len(loops), vs, eids, signs, float(lengths.sum()), centroid))
    return loops
