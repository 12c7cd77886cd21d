"""The stripe texture function at arbitrary surface points (vectorised), for pictures and OBJ.

Conventions (planner-math §3): a form σ with period P is integrated along a spanning tree
(``planner.trace.texture.integrate``) to ``value = α mod P`` at the vertices; each face lifts its
corners to ``A_0, A_1, A_2`` (``A_0 + P k`` after a full turn, k the stripe index). Inside a
face with barycentrics b, Knöppel et al.'s interpolant is

    ``α(b) = b_0 A_0 + b_1 (A_1 − P k/3) + b_2 (A_2 − 2 P k/3) + P k Λ(b)``,

with ``Λ`` the piecewise angle about the barycentre (0, 1/3, 2/3 at the corners; the scalar
version is ``planner.constraints.points.knoppel_angle``). For k = 0 it is the linear
interpolant. The stripe is where ``α mod P ∈ (0, P/2)``, centred on the level P/4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.texture import integrate, lifted_values


@dataclass
class FaceTexture:
    """Lifted corner values of every face for one form."""

    period: float
    corners: np.ndarray  # (F, 3) A_0, A_1, A_2
    k: np.ndarray  # (F,) int stripe index


def face_texture(mesh: Mesh, sigma: np.ndarray, period: float, root: int = 0,
                 name: str = "form") -> FaceTexture:
    """Integrate ``sigma`` from ``root`` (raises ``planner.trace.texture.TraceError`` if it is
    not closed modulo ``period``)."""
    tex = integrate(mesh, sigma, period, 0.25 * period, root=root, name=name)
    A = lifted_values(tex, mesh)
    return FaceTexture(period, A[:, :3].copy(), tex.face_k.astype(np.int64))


def knoppel_angles(b: np.ndarray) -> np.ndarray:
    """Vectorised Λ(b) for (n, 3) barycentrics (see the module docstring)."""
    bi, bj, bk = b[:, 0], b[:, 1], b[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_k = (1.0 + (bj - bi) / (1.0 - 3.0 * bk)) / 6.0
        lam_i = (3.0 + (bk - bj) / (1.0 - 3.0 * bi)) / 6.0
        lam_j = (5.0 + (bi - bk) / (1.0 - 3.0 * bj)) / 6.0
    out = np.where((bk <= bi) & (bk <= bj), lam_k, np.where((bi <= bj) & (bi <= bk), lam_i, lam_j))
    return np.nan_to_num(out, nan=0.0)  # the barycentre itself: any angle


def values_at(tex: FaceTexture, faces: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """α at the points ``(faces[n], bary[n])`` (lifted, i.e. defined up to multiples of P)."""
    A = tex.corners[faces]
    k = tex.k[faces].astype(float)
    P = tex.period
    shifted = A - P * k[:, None] * np.array([0.0, 1.0 / 3.0, 2.0 / 3.0])
    return np.einsum("ij,ij->i", bary, shifted) + P * k * knoppel_angles(bary)


def in_stripe(tex: FaceTexture, faces: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """True where ``α mod P ∈ [0, P/2)`` (the stripe)."""
    return np.mod(values_at(tex, faces, bary), tex.period) < 0.5 * tex.period
