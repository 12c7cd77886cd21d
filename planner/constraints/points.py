"""Points on the surface and the one in-face routine ``f(end) − f(start)``.

Conventions (``planner.mesh.record``, planner-math §3–4):

* A ``SurfacePoint`` is ``(face, bary)`` with ``bary = (b0, b1, b2)`` on the face's corners
  ``(v0, v1, v2)``, ``b ≥ 0``, ``Σ b = 1``. A point on an edge or at a vertex belongs to every
  face that holds that edge or vertex (``faces_holding``).
* The stripe texture ``f`` on a face, relative to its corner v0, is linear in σ:
  ``f(b) − f(v0) = g0 σ(0→1) + g1 σ(1→2) + g2 σ(2→0)`` with, on a regular face,
  ``g = (b1 + b2, b2, 0)`` (so ``f(b) − f(v0) = b1 σ(0→1) + b2 σ(0→2)``) and, on a singular face
  (``d1σ = P k``, k ≠ 0; Knöppel et al. 2015 interpolant), ``g = (b1 + b2 + κ, b2 + κ, κ)`` with
  ``κ = Λ(b) − (b1 + 2 b2)/3`` and ``Λ`` the piecewise angle about the barycentre
  (planner-math §3). In a singular face the value is only defined mod P, which is all that
  stripe placement needs.
* ``σ(m→m+1) = face_signs[f, m] · σ[face_edges[f, m]]`` converts to canonical edges.
* ``face_difference`` returns the row of ``f(end) − f(start)`` for two points in one face; every
  path integral, level-set, placement and alignment row is a sum of these and of edge terms.
  (This is the true difference; the paper's printed level-set summand has the opposite sign.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.constraints.tolerances import BARY_TOL, BARYCENTRE_TOL
from planner.mesh.record import Mesh


@dataclass(frozen=True)
class SurfacePoint:
    """A point on face ``face`` with barycentric coordinates ``bary`` on its corners."""

    face: int
    bary: tuple[float, float, float]

    @property
    def b(self) -> np.ndarray:
        return np.asarray(self.bary, dtype=float)


def point_at_vertex(mesh: Mesh, v: int) -> SurfacePoint:
    f = int(np.nonzero((mesh.faces == v).any(axis=1))[0][0])
    b = tuple(float(x) for x in (mesh.faces[f] == v))
    return SurfacePoint(f, b)  # type: ignore[arg-type]


def point_on_edge(mesh: Mesh, i: int, j: int, t: float) -> SurfacePoint:
    """The point ``(1 − t)·x_i + t·x_j`` on the edge joining i and j (KeyError if none)."""
    e, _ = mesh.edge_id(i, j)
    f = int(mesh.edge_faces[e, 0] if mesh.edge_faces[e, 0] >= 0 else mesh.edge_faces[e, 1])
    corners = list(mesh.faces[f])
    b = [0.0, 0.0, 0.0]
    b[corners.index(i)] = 1.0 - t
    b[corners.index(j)] = t
    return SurfacePoint(f, tuple(b))  # type: ignore[arg-type]


def support(mesh: Mesh, p: SurfacePoint) -> tuple[int, ...]:
    """Vertices whose barycentric weight is positive (1 = vertex, 2 = edge, 3 = interior)."""
    return tuple(int(mesh.faces[p.face, m]) for m in range(3) if p.bary[m] > BARY_TOL)


def faces_holding(mesh: Mesh, p: SurfacePoint) -> list[int]:
    """Every face that contains the point (its own face first)."""
    verts = support(mesh, p)
    if len(verts) == 3:
        return [p.face]
    mask = np.ones(mesh.n_faces, dtype=bool)
    for v in verts:
        mask &= (mesh.faces == v).any(axis=1)
    others = [int(f) for f in np.nonzero(mask)[0] if f != p.face]
    return [p.face, *others]


def bary_in(mesh: Mesh, p: SurfacePoint, face: int) -> np.ndarray:
    """The point's barycentric coordinates in another face that holds it."""
    if face == p.face:
        return p.b
    out = np.zeros(3)
    corners = list(mesh.faces[face])
    for m in range(3):
        w = p.bary[m]
        if w > BARY_TOL:
            out[corners.index(int(mesh.faces[p.face, m]))] = w
    return out / out.sum()


def position(mesh: Mesh, p: SurfacePoint) -> np.ndarray:
    return p.b @ mesh.vertices[mesh.faces[p.face]]


def knoppel_angles(b: np.ndarray) -> np.ndarray:
    """Λ(b) ∈ [0, 1) for (n, 3) barycentrics: 0 at corner 0, 1/3 at corner 1, 2/3 at corner 2,
    linear along edges, constant on rays from the barycentre (0 at the barycentre itself, where
    any angle is as good). The one implementation of Λ: the constraint rows (``knoppel_angle``)
    and the stripe pictures (``planner.export.stripes``) both use it."""
    b = np.asarray(b, dtype=float)
    bi, bj, bk = b[:, 0], b[:, 1], b[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_k = (1.0 + (bj - bi) / (1.0 - 3.0 * bk)) / 6.0  # sector opposite corner 2
        lam_i = (3.0 + (bk - bj) / (1.0 - 3.0 * bi)) / 6.0  # opposite corner 0
        lam_j = (5.0 + (bi - bk) / (1.0 - 3.0 * bj)) / 6.0  # opposite corner 1
    out = np.where((bk <= bi) & (bk <= bj), lam_k,
                   np.where((bi <= bj) & (bi <= bk), lam_i, lam_j))
    return np.nan_to_num(out, nan=0.0)


def knoppel_angle(b: np.ndarray) -> float:
    """Λ(b) of one point (``knoppel_angles``)."""
    return float(knoppel_angles(np.asarray(b, dtype=float).reshape(1, 3))[0])


def is_barycentre(b: np.ndarray, tol: float = BARYCENTRE_TOL) -> bool:
    return bool(np.all(np.abs(np.asarray(b) - 1.0 / 3.0) < tol))


def cycle_coefficients(b: np.ndarray, singular: bool) -> np.ndarray:
    """``g`` with ``f(b) − f(v0) = g · (σ(0→1), σ(1→2), σ(2→0))`` (module docstring)."""
    b = np.asarray(b, dtype=float)
    kappa = knoppel_angle(b) - (b[1] + 2.0 * b[2]) / 3.0 if singular else 0.0
    return np.array([b[1] + b[2] + kappa, b[2] + kappa, kappa])


def face_difference(mesh: Mesh, face: int, b_start: np.ndarray, b_end: np.ndarray,
                    singular: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Row of ``f(end) − f(start)`` for two points of one face: (edge ids (3,), coefficients (3,))
    on canonical edges, so the value is ``coefficients · σ[edge ids]``."""
    g = cycle_coefficients(b_end, singular) - cycle_coefficients(b_start, singular)
    return (mesh.face_edges[face].copy(), g * mesh.face_signs[face].astype(float))
