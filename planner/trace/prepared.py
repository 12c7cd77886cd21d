"""What the tracer needs of a mesh before any form (``PreparedMesh``): S2 traces one mesh many
times (every course state of a plan), so these are made once per plan and passed along.

Holds the integration root (``root_vertex``: the first vertex of the start boundary loop, the
one with the lowest mean time; loop 0 without a time function; vertex 0 without loops), the
BFS spanning tree from it (``texture.spanning_tree``), the exterior derivative ``d1`` (the
integration's closedness check), the face corners, unit normals and the terms of the
per-face gradient ``∇ lin(A) = (1/2A) Σ_m A_m (N × e_m)`` (e_m: the edge opposite corner m,
from corner m + 1 to m + 2; 2A floored at ``DIVISOR_FLOOR``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from planner.dec import d1, face_normals
from planner.mesh.record import Mesh
from planner.trace.texture import SpanningTree, TraceError, spanning_tree
from planner.trace.tolerances import DIVISOR_FLOOR


@dataclass(frozen=True, eq=False)
class PreparedMesh:
    """Form-independent arrays of one mesh and root (module docstring)."""

    mesh: Mesh
    root: int
    tree: SpanningTree
    corners: np.ndarray  # (F, 3, 3) vertex positions of every face's corners
    normals: np.ndarray  # (F, 3) unit normals
    edge_terms: np.ndarray  # (3, F, 3) N × e_m for corner m
    area2: np.ndarray  # (F,) twice the face area, floored
    d1: sp.csr_matrix  # the exterior derivative on 1-forms (``planner.dec.d1``)

    def check(self, mesh: Mesh, root: int) -> None:
        """Raise ``TraceError`` unless this was prepared for ``mesh`` and ``root``."""
        if mesh is not self.mesh or root != self.root:
            raise TraceError("the prepared mesh belongs to another mesh or root vertex (make "
                             "it with prepare_mesh(mesh, time) for this plan)")

    def gradients(self, A: np.ndarray) -> np.ndarray:
        """∇ of the linear interpolant of corner values A (F, 3) on every face (F, 3)."""
        g = np.zeros((len(A), 3))
        for m in range(3):
            g += A[:, m:m + 1] * self.edge_terms[m]
        return g / self.area2[:, None]


def root_vertex(mesh: Mesh, time: np.ndarray | None) -> int:
    """The integration root of both forms (module docstring)."""
    if not mesh.loops:
        return 0
    if time is None:
        return int(mesh.loops[0].vertices[0])
    t = np.asarray(time, dtype=float)
    loop = min(mesh.loops, key=lambda lp: float(np.mean(t[lp.vertices])))
    return int(loop.vertices[0])


def prepare_mesh(mesh: Mesh, time: np.ndarray | None = None) -> PreparedMesh:
    """``PreparedMesh`` of ``mesh`` with the root that ``time`` gives (``root_vertex``)."""
    root = root_vertex(mesh, time)
    x = mesh.vertices[mesh.faces]
    normals, _ = face_normals(mesh)
    n2 = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    area2 = np.maximum(np.linalg.norm(n2, axis=1), DIVISOR_FLOOR)
    terms = np.stack([np.cross(normals, x[:, (m + 2) % 3] - x[:, (m + 1) % 3])
                      for m in range(3)])
    return PreparedMesh(mesh, root, spanning_tree(mesh, root), x, normals, terms, area2,
                        d1(mesh))
