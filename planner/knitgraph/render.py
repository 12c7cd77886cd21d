"""``knitgraph.png``: a picture of a knit graph on its mesh (Pillow).

Two orthographic views side by side (from −y and from +y, z up). The mesh, when given, is drawn
as Lambert-shaded grey faces back to front (painter's algorithm); course edges are drawn in
blue, wale edges in orange, each only where the face holding its first node faces the viewer
(so the far side does not clutter the picture; without faces every edge is drawn). Markers:
red dots at short-row ends (the ends of open rows), green squares at increases (two col_out),
purple squares at decreases (two col_in).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitgraph.tolerances import DIVISOR_FLOOR, MIN_SPAN
from planner.mesh.record import Mesh

COURSE = (40, 90, 200)
WALE = (230, 130, 20)
SHORT_END = (210, 30, 30)
INCREASE = (20, 160, 60)
DECREASE = (140, 40, 170)


def write_knitgraph_png(graph: KnitGraph, path: str | Path, *, mesh: Mesh | None = None,
                     node_faces: np.ndarray | None = None, size: int = 640) -> None:
    """Write the two-view picture to ``path`` (PNG)."""
    img = Image.new("RGB", (2 * size, size), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    pts = graph.positions if mesh is None else np.vstack([graph.positions, mesh.vertices])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float(max(hi[0] - lo[0], hi[2] - lo[2], MIN_SPAN))
    centre = 0.5 * (lo + hi)
    scale = 0.9 * size / span
    for view, sign in enumerate((1.0, -1.0)):  # sign: +1 looks along +y (from −y)
        ox = view * size

        def project(p: np.ndarray, sign: float = sign, ox: int = ox) -> np.ndarray:
            x = sign * (p[..., 0] - centre[0]) * scale + size / 2 + ox
            y = -(p[..., 2] - centre[2]) * scale + size / 2
            return np.stack([x, y], axis=-1)

        facing = None
        if mesh is not None:
            x = mesh.vertices[mesh.faces]
            n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
            n /= np.maximum(np.linalg.norm(n, axis=1), DIVISOR_FLOOR)[:, None]
            toward = -sign * n[:, 1]  # component toward the viewer
            facing = toward > 0
            order = np.argsort(sign * x[:, :, 1].mean(axis=1))[::-1]  # far faces first
            for f in order:
                shade = int(170 + 70 * abs(toward[f]))
                poly = [tuple(q) for q in project(x[f])]
                draw.polygon(poly, fill=(shade, shade, shade))
        visible = np.ones(graph.n, dtype=bool)
        if facing is not None and node_faces is not None and len(node_faces) == graph.n:
            visible = facing[np.asarray(node_faces, dtype=np.int64)]
        q = project(graph.positions)
        for edges, colour in ((graph.wale_edges(), WALE), (graph.course_edges(), COURSE)):
            for a, b in edges:
                if visible[a] or visible[b]:
                    draw.line([tuple(q[a]), tuple(q[b])], fill=colour, width=2)
        for i in np.nonzero(visible)[0]:
            x0, y0 = q[i]
            if (graph.col_out[i] != NONE).all():
                draw.rectangle([x0 - 4, y0 - 4, x0 + 4, y0 + 4], fill=INCREASE)
            if (graph.col_in[i] != NONE).all():
                draw.rectangle([x0 - 4, y0 - 4, x0 + 4, y0 + 4], fill=DECREASE)
            if graph.row_in[i] == NONE or graph.row_out[i] == NONE:
                draw.ellipse([x0 - 4, y0 - 4, x0 + 4, y0 + 4], fill=SHORT_END)
    img.save(Path(path), format="PNG")
