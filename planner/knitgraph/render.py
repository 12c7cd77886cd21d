"""``knitgraph.png``: a picture of a knit graph on its mesh (NumPy rasterised, Pillow encodes).

Two orthographic views side by side (from −y and from +y, z up). The mesh, when given, is drawn
as Lambert-shaded grey faces (shade ``170 + 70 |n_y|``) in painter's order: where faces overlap
on screen the one whose centroid is nearest the viewer shows. Course edges are drawn in blue
over wale edges in orange, 2 pixels wide, each only where the face holding one of its nodes
faces the viewer (so the far side does not clutter the picture; without faces every edge is
drawn). Markers: red dots at short-row ends (the ends of open rows), green squares at
increases (two col_out), purple squares at decreases (two col_in); 9 pixels across.

Everything is drawn in bulk (``planner.export.raster``, whose docstring gives the pixel
conventions), so a 100k-face mesh costs a few array passes rather than a loop per face.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from planner.export.raster import cover_lines, cover_markers, cover_triangles
from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitgraph.tolerances import DIVISOR_FLOOR, MIN_SPAN
from planner.mesh.record import Mesh

COURSE = (40, 90, 200)
WALE = (230, 130, 20)
SHORT_END = (210, 30, 30)
INCREASE = (20, 160, 60)
DECREASE = (140, 40, 170)
BACKGROUND = (255, 255, 255)
LINE_WIDTH = 2
MARKER_RADIUS = 4


def knitgraph_image(graph: KnitGraph, *, mesh: Mesh | None = None,
                    node_faces: np.ndarray | None = None, size: int = 640) -> np.ndarray:
    """The two-view picture as a (size, 2·size, 3) uint8 array."""
    pts = graph.positions if mesh is None else np.vstack([graph.positions, mesh.vertices])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(max(hi[0] - lo[0], hi[2] - lo[2], MIN_SPAN))
    centre = 0.5 * (lo + hi)
    scale = 0.9 * size / span
    marked = _marked_nodes(graph)
    course, wale = graph.course_edges(), graph.wale_edges()
    if mesh is not None:
        x = mesh.vertices[mesh.faces]
        n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        n_y = n[:, 1] / np.maximum(np.linalg.norm(n, axis=1), DIVISOR_FLOOR)
        grey = (170 + 70 * np.abs(n_y)).astype(np.uint8)  # int(): truncation, as before
        mid_y = x[:, :, 1].mean(axis=1)
    views = []
    for sign in (1.0, -1.0):  # +1 looks along +y (from −y); each view is its own square

        def project(p: np.ndarray, sign: float = sign) -> tuple[np.ndarray, np.ndarray]:
            return (sign * (p[..., 0] - centre[0]) * scale + size / 2,
                    -(p[..., 2] - centre[2]) * scale + size / 2)

        img = np.empty((size * size, 3), dtype=np.uint8)
        img[:] = BACKGROUND
        visible = np.ones(graph.n, dtype=bool)
        if mesh is not None:
            fx, fy = project(x)
            # painter's order as a z-buffer on a constant depth per face: its centroid's
            # distance along the view direction (nearest drawn last = least depth wins)
            cov = cover_triangles(fx, fy, sign * mid_y, size, size).face.reshape(-1)
            hit = np.flatnonzero(cov >= 0)
            img[hit] = grey[cov[hit]][:, None]
            facing = -sign * n_y > 0  # the normal has a component toward the viewer
            if node_faces is not None and len(node_faces) == graph.n:
                visible = facing[np.asarray(node_faces, dtype=np.int64)]
        qx, qy = project(graph.positions)
        for edges, colour in ((wale, WALE), (course, COURSE)):  # courses on top
            e = edges[visible[edges[:, 0]] | visible[edges[:, 1]]]
            a, b = e[:, 0], e[:, 1]
            img[cover_lines(qx[a], qy[a], qx[b], qy[b], size, size, LINE_WIDTH)] = colour
        for mask, colour, round_ in ((marked[0], INCREASE, False),
                                     (marked[1], DECREASE, False),
                                     (marked[2], SHORT_END, True)):
            i = np.flatnonzero(mask & visible)
            img[cover_markers(qx[i], qy[i], MARKER_RADIUS, size, size, round_=round_)] = colour
        views.append(img.reshape(size, size, 3))
    return np.concatenate(views, axis=1)


def _marked_nodes(graph: KnitGraph) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(increases, decreases, short-row ends) as (n,) masks."""
    return ((graph.col_out != NONE).all(axis=1), (graph.col_in != NONE).all(axis=1),
            (graph.row_in == NONE) | (graph.row_out == NONE))


def write_knitgraph_png(graph: KnitGraph, path: str | Path, *, mesh: Mesh | None = None,
                     node_faces: np.ndarray | None = None, size: int = 640) -> None:
    """Write the two-view picture to ``path`` (PNG)."""
    img = knitgraph_image(graph, mesh=mesh, node_faces=node_faces, size=size)
    Image.fromarray(img, "RGB").save(Path(path), format="PNG")
