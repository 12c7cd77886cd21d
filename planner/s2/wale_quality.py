"""Per-face size of a stripe form: how far ``|∇β|`` is from 1 (stitch width = P / |∇β|).

Conventions (``planner.mesh.record``, ``planner.dec``): σ is a 1-form on canonical edges; on face
(x0, x1, x2) its three values along the corner edges 0→1, 1→2, 2→0 (``face_signs`` orient
them) are matched in the least-squares sense by a vector g in the face plane,
``g·(x_{m+1} − x_m) ≈ σ_m`` for m = 0, 1 (the third follows when the face is closed,
``d1σ = 0``; on a singular face, where ``d1σ = Pk``, the two-edge fit is one of the choices and
the share below weighs such faces by area like any other). For σ = d0 u with u linear, g = ∇u.
"""

from __future__ import annotations

import numpy as np

from planner.dec import face_normals
from planner.mesh.record import Mesh
from planner.s2.tolerances import TINY


def form_vectors(mesh: Mesh, sigma: np.ndarray) -> np.ndarray:
    """(F, 3): the face vector g of σ (module docstring)."""
    x = mesh.vertices[mesh.faces]
    s = np.asarray(sigma, dtype=float)[mesh.face_edges] * mesh.face_signs
    e0, e1 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 1]
    g00 = np.einsum("ij,ij->i", e0, e0)
    g01 = np.einsum("ij,ij->i", e0, e1)
    g11 = np.einsum("ij,ij->i", e1, e1)
    det = np.maximum(g00 * g11 - g01 ** 2, TINY)
    a = (g11 * s[:, 0] - g01 * s[:, 1]) / det
    b = (g00 * s[:, 1] - g01 * s[:, 0]) / det
    return a[:, None] * e0 + b[:, None] * e1


def unit_share(mesh: Mesh, sigma: np.ndarray, tol: float = 0.1) -> float:
    """Share of the surface area where ``| |g| − 1 | ≤ tol`` (g = ``form_vectors``)."""
    _, area = face_normals(mesh)
    size = np.linalg.norm(form_vectors(mesh, sigma), axis=1)
    return float(area[np.abs(size - 1.0) <= tol].sum() / max(area.sum(), TINY))
