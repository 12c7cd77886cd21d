"""Discrete exterior calculus on a ``planner.mesh.Mesh`` (conventions of ``planner.mesh.record``).

* ``d0`` (E×V): ``(d0 u)_e = u_j − u_i`` for the canonical edge ``e = (i, j)``, ``i < j``.
* ``d1`` (F×E): ``(d1 σ)_f = Σ_m s_{f,m} σ_{e(f,m)}``, the sum of σ around the face's CCW cycle
  (about the outward normal). ``d1 · d0 = 0``.
* Stokes: ``Σ_f (d1 σ)_f = Σ_loops ∮ σ`` with loops in the induced orientation.
* Cotan weights (the diagonal Hodge star ⋆1): ``w_e = ½ Σ cot θ`` over the angles opposite e in
  its one or two faces. The energy norm ``‖W(σ−ω)‖²`` uses ``W = diag(√w)``, i.e.
  ``Σ_e w_e (σ_e − ω_e)²``, with ``w`` clamped below at ``WEIGHT_FLOOR`` (obtuse triangles make
  the raw weight zero or negative, which would make the energy indefinite).
* Laplacian ``L = d0ᵀ diag(w) d0`` (positive semidefinite; raw, unclamped weights).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from planner.mesh.record import Mesh
from planner.tolerances import DIVISOR_FLOOR, WEIGHT_FLOOR


def d0(mesh: Mesh) -> sp.csr_matrix:
    E = mesh.n_edges
    rows = np.repeat(np.arange(E), 2)
    cols = mesh.edges.reshape(-1)
    vals = np.tile([-1.0, 1.0], E)
    return sp.csr_matrix((vals, (rows, cols)), shape=(E, mesh.n_vertices))


def d1(mesh: Mesh) -> sp.csr_matrix:
    F = mesh.n_faces
    rows = np.repeat(np.arange(F), 3)
    return sp.csr_matrix((mesh.face_signs.reshape(-1).astype(float),
                          (rows, mesh.face_edges.reshape(-1))), shape=(F, mesh.n_edges))


def face_normals(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (F,3), areas (F,))."""
    x = mesh.vertices[mesh.faces]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    a2 = np.linalg.norm(n, axis=1)
    return n / np.maximum(a2, DIVISOR_FLOOR)[:, None], 0.5 * a2


def cotan_weights(mesh: Mesh) -> np.ndarray:
    """Raw cotan weights ``w_e`` (E,), ½ cot per adjacent face (one face on the boundary)."""
    x = mesh.vertices[mesh.faces]
    w = np.zeros(mesh.n_edges)
    for m in range(3):
        # edge from corner m to m+1 is opposite corner m+2
        o = x[:, (m + 2) % 3]
        a = x[:, m] - o
        b = x[:, (m + 1) % 3] - o
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        cot = np.einsum("ij,ij->i", a, b) / np.maximum(cross, DIVISOR_FLOOR)
        np.add.at(w, mesh.face_edges[:, m], 0.5 * cot)
    return w


def energy_weights(mesh: Mesh, floor: float = WEIGHT_FLOOR) -> np.ndarray:
    """Clamped weights for ``Σ_e w_e (σ_e − ω_e)²`` (see module docstring)."""
    return np.maximum(cotan_weights(mesh), floor)


def laplacian(mesh: Mesh) -> sp.csr_matrix:
    """``L = d0ᵀ diag(w) d0`` with raw cotan weights (V×V, symmetric PSD)."""
    D = d0(mesh)
    return (D.T @ sp.diags(cotan_weights(mesh)) @ D).tocsr()
