"""Generated test shapes (no licence questions): open tubes, bent tubes, open caps.

All faces are CCW about the outward normal (see ``planner.mesh.record``). Units are whatever the
caller passes (the planner's default unit is the millimetre).
"""

from __future__ import annotations

import numpy as np

from planner.mesh.record import Mesh, build_mesh


def _tube_faces(rings: int, around: int) -> np.ndarray:
    faces = []
    for r in range(rings - 1):
        for a in range(around):
            i0 = r * around + a
            i1 = r * around + (a + 1) % around
            j0 = i0 + around
            j1 = i1 + around
            # ring r+1 above ring r, angle increasing CCW seen from +z: outward normal
            faces.append((i0, i1, j1))
            faces.append((i0, j1, j0))
    return np.array(faces, dtype=np.int64)


def cylinder(rings: int = 27, around: int = 10, radius: float = 1.0, height: float = 6.0,
             jitter: float = 0.0, seed: int = 0) -> Mesh:
    """Open tube along +z: ``rings`` rings of ``around`` vertices, from z=0 to z=height.
    ``jitter`` (a fraction of the ring spacing) displaces interior vertices to break symmetry."""
    z = np.linspace(0.0, height, rings)
    t = 2 * np.pi * np.arange(around) / around
    zz, tt = np.meshgrid(z, t, indexing="ij")
    if jitter:
        rng = np.random.default_rng(seed)
        dz = height / (rings - 1)
        zz[1:-1] += jitter * dz * rng.uniform(-0.5, 0.5, zz[1:-1].shape)
        tt[1:-1] += jitter * (2 * np.pi / around) * rng.uniform(-0.5, 0.5, tt[1:-1].shape)
    verts = np.column_stack([radius * np.cos(tt).ravel(), radius * np.sin(tt).ravel(),
                             zz.ravel()])
    return build_mesh(verts, _tube_faces(rings, around))


def curved_cylinder(rings: int = 9, around: int = 6, radius: float = 1.0,
                    bend_radius: float = 3.0, angle: float = np.pi / 2) -> Mesh:
    """Open tube bent through ``angle`` about the y axis (an elbow); starts at z=0 going +z."""
    s = np.linspace(0.0, angle, rings)
    t = 2 * np.pi * np.arange(around) / around
    verts = []
    for phi in s:
        centre = np.array([bend_radius * (1 - np.cos(phi)), 0.0, bend_radius * np.sin(phi)])
        tangent = np.array([np.sin(phi), 0.0, np.cos(phi)])
        e1 = np.array([np.cos(phi), 0.0, -np.sin(phi)])  # in-plane normal, x at phi=0
        e2 = np.cross(tangent, e1)  # y
        for a in t:
            verts.append(centre + radius * (np.cos(a) * e1 + np.sin(a) * e2))
    return build_mesh(np.array(verts), _tube_faces(rings, around))


def hemisphere_band(rings: int = 7, around: int = 32, radius: float = 1.0,
                    top_latitude: float = np.radians(75.0)) -> Mesh:
    """Sphere band open at both ends: ``rings`` rings of ``around`` vertices from the equator
    (loop at z=0) up to ``top_latitude`` (the paper's 7 × 32 "hemisphere", open at the pole)."""
    lat = np.linspace(0.0, top_latitude, rings)
    t = 2 * np.pi * np.arange(around) / around
    verts = [[radius * np.cos(b) * np.cos(a), radius * np.cos(b) * np.sin(a), radius * np.sin(b)]
             for b in lat for a in t]
    return build_mesh(np.array(verts), _tube_faces(rings, around))


def cap(rings: int = 8, around: int = 24, radius: float = 1.0) -> Mesh:
    """Closed-top hemisphere (a hat): rim at z=0, a single pole vertex at z=radius."""
    lat = np.linspace(0.0, np.pi / 2, rings + 1)[:-1]
    t = 2 * np.pi * np.arange(around) / around
    verts = [[radius * np.cos(b) * np.cos(a), radius * np.cos(b) * np.sin(a), radius * np.sin(b)]
             for b in lat for a in t]
    verts.append([0.0, 0.0, radius])
    faces = list(_tube_faces(rings, around))
    pole = len(verts) - 1
    top = (rings - 1) * around
    for a in range(around):
        faces.append((top + a, top + (a + 1) % around, pole))
    return build_mesh(np.array(verts), np.array(faces))
