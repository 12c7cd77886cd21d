"""Guidance 1-forms ω_c (courses) and ω_w (wales) from the time function (paper Eqn. 3).

Conventions (planner-math §0 and §2; mesh conventions of ``planner.mesh.record``):

* Face gradient of the piecewise-linear ``h`` on face (x0, x1, x2) with area A and unit outward
  normal N: ``∇h_f = (1/2A) Σ_m h_m (N × e_m)``, ``e_m = x_{m+2} − x_{m+1}`` (the edge opposite
  corner m, CCW). Exact for linear h.
* Unit field per face ``g_f = ∇h_f / |∇h_f|``. Faces with ``|∇h_f| ≤ GRADIENT_FLOOR ·
  median|∇h|`` (saddles, flat spots of h) have no direction: they get ``g_f = 0`` and are left
  out of the edge averages below.
* Wale field ``g⊤_f = N_f × g_f``: +90° about the outward normal (right-hand rule), i.e. to the
  left of ∇h seen from outside.
* Edge form on the canonical edge i→j: ``ω_ij = mean(g_l, g_r) · (x_j − x_i)`` over the adjacent
  faces that have a direction. With both faces that is the paper's ``½(g_l + g_r)·e_ij``; a
  boundary edge (one face) uses that face's ``g`` (no halving; it matters for ∮ω_w).
* Units: g is unit length, so ω has the mesh's length unit; for uniform ∇h, ``ω = d0(g·x)``.
"""

from __future__ import annotations

import numpy as np

from planner.dec import face_normals
from planner.mesh.record import Mesh
from planner.tolerances import DIVISOR_FLOOR, GRADIENT_FLOOR


def face_gradients(mesh: Mesh, h: np.ndarray) -> np.ndarray:
    """Per-face gradient ``∇h_f`` (F, 3) of the piecewise-linear ``h`` (V,)."""
    x = mesh.vertices[mesh.faces]
    n, area = face_normals(mesh)
    hv = np.asarray(h, dtype=float)[mesh.faces]
    grad = np.zeros((mesh.n_faces, 3))
    for m in range(3):
        e = x[:, (m + 2) % 3] - x[:, (m + 1) % 3]
        grad += hv[:, m, None] * np.cross(n, e)
    return grad / (2.0 * np.maximum(area, DIVISOR_FLOOR))[:, None]


def unit_fields(mesh: Mesh, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(g (F,3), g⊤ = N×g (F,3), flat (F,) bool): unit course and wale directions per face and
    the faces where ``|∇h|`` is too small to have one (their rows of g and g⊤ are 0)."""
    grad = face_gradients(mesh, h)
    norm = np.linalg.norm(grad, axis=1)
    ref = float(np.median(norm)) if len(norm) else 0.0
    flat = norm <= GRADIENT_FLOOR * max(ref, DIVISOR_FLOOR)
    g = np.where(flat[:, None], 0.0, grad / np.maximum(norm, DIVISOR_FLOOR)[:, None])
    n, _ = face_normals(mesh)
    return g, np.cross(n, g), flat


def edge_form(mesh: Mesh, field: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """1-form (E,) of a per-face vector field: the mean over the adjacent ``valid`` faces of
    ``field_f · (x_j − x_i)`` for each canonical edge i→j (0 where no adjacent face is valid)."""
    ef = mesh.edge_faces
    vec = mesh.vertices[mesh.edges[:, 1]] - mesh.vertices[mesh.edges[:, 0]]
    total = np.zeros(mesh.n_edges)
    count = np.zeros(mesh.n_edges)
    for side in range(2):
        f = ef[:, side]
        ok = f >= 0
        ok[ok] &= valid[f[ok]]
        total[ok] += np.einsum("ij,ij->i", field[f[ok]], vec[ok])
        count[ok] += 1
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def guidance_forms(mesh: Mesh, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ω_course, ω_wale), each (E,): Eqn. 3 with ∇h/|∇h| and with (∇h)⊤ = N × ∇h/|∇h|."""
    g, g_rot, flat = unit_fields(mesh, h)
    valid = ~flat
    return edge_form(mesh, g, valid), edge_form(mesh, g_rot, valid)
