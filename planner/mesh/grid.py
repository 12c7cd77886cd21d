"""A jittered planar grid (a disc-like test surface in the z = 0 plane, normals towards +z).

Interior and boundary vertices alike are displaced by up to ``jitter`` (in grid units) in x and
y, so no two faces are congruent; faces are CCW seen from +z (``planner.mesh.record``).
"""

from __future__ import annotations

import numpy as np

from planner.mesh.record import Mesh, build_mesh


def planar_grid(n: int = 6, jitter: float = 0.25, seed: int = 0) -> Mesh:
    """``n × n`` vertices on the unit-spaced grid, two triangles per cell."""
    rng = np.random.default_rng(seed)
    pts = np.array([[x, y, 0.0] for y in range(n) for x in range(n)], dtype=float)
    pts[:, :2] += rng.uniform(-jitter, jitter, (n * n, 2))
    faces = []
    for y in range(n - 1):
        for x in range(n - 1):
            i = y * n + x
            faces += [(i, i + 1, i + n + 1), (i, i + n + 1, i + n)]
    return build_mesh(pts, np.array(faces))
