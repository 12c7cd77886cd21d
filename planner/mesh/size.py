"""How big a mesh is, and whether the knit's periods fit it.

Units are the mesh's after ``--scale`` (millimetres). ``size_facts`` gives the axis-aligned
bounding box, the surface area and the median edge length; ``period_warnings`` says when the
chosen periods look like a unit mistake: a period larger than a tenth of the mesh's smallest
bounding-box extent, or a knit graph with fewer than 3 rows. Each warning suggests the
``--scale`` that would make the mesh millimetres if it was drawn in centimetres or metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.mesh.record import Mesh

MIN_ROWS = 3
PERIODS_PER_EXTENT = 10  # the smallest extent should hold at least this many periods


def size_facts(mesh: Mesh) -> dict[str, Any]:
    v = mesh.vertices
    lo, hi = v.min(axis=0), v.max(axis=0)
    a, b, c = (v[mesh.faces[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    edges = np.linalg.norm(v[mesh.edges[:, 1]] - v[mesh.edges[:, 0]], axis=1)
    return {"bbox": {"min": lo.tolist(), "max": hi.tolist(), "size": (hi - lo).tolist()},
            "area": float(area), "median_edge": float(np.median(edges))}


def _scale_hint(extent: float, period: float) -> str:
    for factor in (10, 100, 1000):
        if period <= extent * factor / PERIODS_PER_EXTENT:
            return f" (did you mean --scale {factor}? meshes are read in millimetres)"
    return ""


def period_warnings(mesh: Mesh, course_height: float, wale_width: float,
                    rows: int | None = None) -> list[str]:
    """Plain-language warnings for periods that do not fit the mesh (empty when they do)."""
    extent = float(np.ptp(mesh.vertices, axis=0).min())
    period = max(course_height, wale_width)
    out = []
    if period > extent / PERIODS_PER_EXTENT:
        out.append(f"the period {period:g} mm is more than a tenth of the mesh's smallest "
                   f"extent ({extent:.3g} mm): the knit will be very coarse"
                   + _scale_hint(extent, period))
    if rows is not None and rows < MIN_ROWS:
        out.append(f"the knit graph has {rows} row{'s' if rows != 1 else ''} (fewer than "
                   f"{MIN_ROWS}): the periods are too large for this mesh"
                   + _scale_hint(extent, period))
    return out
