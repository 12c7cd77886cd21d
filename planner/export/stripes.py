"""The stripe texture function at arbitrary surface points (vectorised), for pictures and OBJ.

Conventions (planner-math §3): a form σ with period P is integrated along a BFS spanning tree
from a root vertex (α = 0 there) to ``value = α mod P`` at the vertices; each face lifts its
corners to ``A_0 = value[v0]``, ``A_1 = A_0 + σ(0→1)``, ``A_2 = A_1 + σ(1→2)`` (and
``A_0 + P k`` after a full turn, k = d1σ/P the stripe index). Inside a face with barycentrics
b, Knöppel et al.'s interpolant is

    ``α(b) = b_0 A_0 + b_1 (A_1 − P k/3) + b_2 (A_2 − 2 P k/3) + P k Λ(b)``,

with ``Λ`` the piecewise angle about the barycentre (0, 1/3, 2/3 at the corners;
``planner.constraints.points.knoppel_angles``, the same Λ the constraint rows use). For k = 0
it is the linear interpolant. The stripe is where ``α mod P ∈ (0, P/2)``, centred on the level P/4.

This is the picture's own light integration (no level choice, no band indices, any mesh size);
``planner.trace.texture`` does the tracer's. ``closure`` is the largest edge mismatch
``|wrap(value_i + σ_ij − value_j)| / P``: 0 when every loop integral is a multiple of P.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.constraints.points import knoppel_angles
from planner.mesh.record import Mesh
from planner.trace.texture import tree_values


@dataclass
class FaceTexture:
    """Lifted corner values of every face for one form."""

    period: float
    corners: np.ndarray  # (F, 3) A_0, A_1, A_2
    k: np.ndarray  # (F,) int stripe index
    closure: float  # max edge mismatch in periods (0 for a form closed mod P)


def integrate_mod(mesh: Mesh, sigma: np.ndarray, period: float, root: int = 0
                  ) -> tuple[np.ndarray, float]:
    """(α mod P at the vertices, closure) by a BFS tree from ``root``."""
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    alpha, _ = tree_values(mesh, sigma, root)  # the tracer's spanning tree, same values
    value = np.mod(alpha, period)
    mis = (value[i] + sigma - value[j]) / period
    closure = float(np.abs(mis - np.rint(mis)).max()) if len(mis) else 0.0
    return value, closure


def face_texture(mesh: Mesh, sigma: np.ndarray, period: float, root: int = 0) -> FaceTexture:
    """Integrate ``sigma`` from ``root`` and lift every face's corners."""
    sigma = np.asarray(sigma, dtype=float)
    value, closure = integrate_mod(mesh, sigma, period, root)
    s = mesh.face_signs.astype(float) * sigma[mesh.face_edges]  # σ(m→m+1)
    A = np.empty((mesh.n_faces, 3))
    A[:, 0] = value[mesh.faces[:, 0]]
    A[:, 1] = A[:, 0] + s[:, 0]
    A[:, 2] = A[:, 1] + s[:, 1]
    k = np.rint(s.sum(axis=1) / period).astype(np.int64)
    return FaceTexture(float(period), A, k, closure)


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
