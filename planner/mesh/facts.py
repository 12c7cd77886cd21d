"""Facts about a mesh an operator needs to choose start and end loops (``knit-station mesh``)."""

from __future__ import annotations

from typing import Any

from planner.mesh.record import Mesh


def mesh_facts(mesh: Mesh) -> dict[str, Any]:
    """``{"vertices", "faces", "loops": [{"id", "vertices", "length", "centroid": [x,y,z]}]}``;
    ``vertices`` of a loop is its vertex count, lengths and centroids in mesh units."""
    return {
        "vertices": mesh.n_vertices,
        "faces": mesh.n_faces,
        "loops": [{"id": lp.id, "vertices": int(len(lp.vertices)), "length": float(lp.length),
                   "centroid": [float(c) for c in lp.centroid]} for lp in mesh.loops],
    }
