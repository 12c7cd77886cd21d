"""Terminal previews of a plan: the course/wale stripes on the mesh and the knit graph's rows.

Projection: vertices are centred and projected on their two principal axes (largest spread
across the screen), the third axis is depth (nearer = larger); cells are twice as tall as wide,
so y is halved. Stripes: a vertex phase is the integral of the 1-form along a breadth-first
spanning tree from vertex 0 (``phi[head] = phi[tail] + sigma[e]`` for edge tail -> head); away
from singular faces it is defined modulo the period, which is all a stripe needs: band
``floor(2 phi / P) mod 2``. A cell shows the nearest face covering its centre, coloured by its
(course band, wale band) pair.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from rich.text import Text
from textual.widgets import Static

STRIPE_STYLES = ["on #3465a4", "on #73d216", "on #cc0000", "on #edd400"]
ROW_STYLES = ["#729fcf", "#fcaf3e"]


def _project(points: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(n,2) cell coordinates and (n,) depth for (n,3) points (see the module docstring)."""
    c = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    axes = c @ vt.T
    xy = axes[:, :2].copy()
    xy[:, 1] *= -0.5  # screen y grows downwards; a cell is about twice as tall as wide
    span = np.ptp(xy, axis=0)
    span[span == 0] = 1.0
    scale = min((width - 1) / span[0], (height - 1) / span[1])
    xy = (xy - xy.min(axis=0)) * scale
    depth = axes[:, 2] if axes.shape[1] > 2 else np.zeros(len(points))
    return xy, depth


def vertex_phase(n_vertices: int, edges: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Integral of ``sigma`` along a BFS tree from vertex 0 (NaN where unreachable)."""
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n_vertices)]
    for (a, b), s in zip(edges, sigma, strict=True):
        adj[a].append((b, s))
        adj[b].append((a, -s))
    phi = np.full(n_vertices, np.nan)
    for root in range(n_vertices):
        if not np.isnan(phi[root]):
            continue
        phi[root] = 0.0
        todo = deque([root])
        while todo:
            v = todo.popleft()
            for w, s in adj[v]:
                if np.isnan(phi[w]):
                    phi[w] = phi[v] + s
                    todo.append(w)
    return phi


def stripe_raster(vertices: np.ndarray, faces: np.ndarray, band: np.ndarray, width: int,
                  height: int) -> np.ndarray:
    """(height, width) int array: -1 empty, else the ``band`` value (per face) of the nearest
    face covering the cell centre."""
    xy, depth = _project(np.asarray(vertices, float), width, height)
    out = np.full((height, width), -1, dtype=np.int64)
    zbuf = np.full((height, width), -np.inf)
    for f, (i, j, k) in enumerate(np.asarray(faces)):
        p = xy[[i, j, k]]
        x0, y0 = np.floor(p.min(axis=0)).astype(int)
        x1, y1 = np.ceil(p.max(axis=0)).astype(int)
        d = float(depth[[i, j, k]].mean())
        m = np.array([[p[1, 0] - p[0, 0], p[2, 0] - p[0, 0]],
                      [p[1, 1] - p[0, 1], p[2, 1] - p[0, 1]]])
        det = np.linalg.det(m)
        for y in range(max(y0, 0), min(y1, height - 1) + 1):
            for x in range(max(x0, 0), min(x1, width - 1) + 1):
                if abs(det) < 1e-12:
                    inside = round(p[0, 0]) == x and round(p[0, 1]) == y
                else:
                    u, v = np.linalg.solve(m, np.array([x, y], float) - p[0])
                    inside = u >= -0.05 and v >= -0.05 and u + v <= 1.05
                if inside and d > zbuf[y, x]:
                    zbuf[y, x] = d
                    out[y, x] = band[f]
    return out


def stripe_bands(vertices, faces, edges, sigma_c, sigma_w, period_c, period_w) -> np.ndarray:
    """Per face: 2 * (course band) + (wale band), bands from the vertex phases."""
    n = len(vertices)
    faces = np.asarray(faces)
    bands = []
    for sigma, period in ((sigma_c, period_c), (sigma_w, period_w)):
        phi = vertex_phase(n, np.asarray(edges), np.asarray(sigma, float))
        bands.append(np.floor(2 * phi[faces].mean(axis=1) / period).astype(np.int64) % 2)
    return 2 * bands[0] + bands[1]


def graph_raster(positions: np.ndarray, rows: list[list[int]], width: int,
                 height: int) -> np.ndarray:
    """(height, width) int array: -1 empty, else the row index of the nearest stitch there."""
    xy, depth = _project(np.asarray(positions, float), width, height)
    out = np.full((height, width), -1, dtype=np.int64)
    zbuf = np.full((height, width), -np.inf)
    for r, row in enumerate(rows):
        for i in row:
            x, y = int(round(xy[i, 0])), int(round(xy[i, 1]))
            if 0 <= x < width and 0 <= y < height and depth[i] > zbuf[y, x]:
                zbuf[y, x] = depth[i]
                out[y, x] = r
    return out


def raster_text(raster: np.ndarray, *, stripes: bool) -> Text:
    text = Text()
    for line in raster:
        for value in line:
            if value < 0:
                text.append(" ")
            elif stripes:
                text.append(" ", style=STRIPE_STYLES[int(value) % 4])
            else:
                text.append("•", style=ROW_STYLES[int(value) % 2])
        text.append("\n")
    return text


class PlanPreview(Static):
    """Shows a raster from ``stripe_raster`` or ``graph_raster`` (or a message)."""

    DEFAULT_CSS = "PlanPreview { border: round $accent; height: 1fr; min-height: 8; }"

    def show_raster(self, title: str, raster: np.ndarray, *, stripes: bool) -> None:
        self.border_title = title
        self.update(raster_text(raster, stripes=stripes))

    def show_message(self, title: str, message: str) -> None:
        self.border_title = title
        self.update(message)
