"""``stripes.png``: both stripe patterns drawn on the mesh (a small software rasteriser).

Layout: a 2 × 2 grid; columns are the course stripes (red) and the wale stripes (blue), rows a
front and a back view (orthographic, the +z axis up, azimuths ``VIEW_AZIMUTHS``). Each pixel
centre is resolved with a z-buffer to the nearest face and its barycentrics, and coloured by
``planner.export.stripes.in_stripe`` at that exact point, so singular faces show the stripe
births and deaths of the interpolant. Shading is Lambert with the light at the eye; faces seen
from behind (the inside of a tube) are drawn darker. Pillow only encodes the PNG.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.dec import face_normals
from planner.export.stripes import FaceTexture, in_stripe
from planner.export.tolerances import DEGENERATE_AREA, DIVISOR_FLOOR, EDGE_SLACK
from planner.mesh.record import Mesh

VIEW_AZIMUTHS = (-60.0, 120.0)  # degrees about +z
VIEW_ELEVATION = 20.0
CHUNK = 2_000_000  # candidate pixels per pass (bounds memory)
BACKGROUND = (255, 255, 255)
COURSE_COLOURS = ((200, 40, 40), (245, 215, 200))  # in stripe, between stripes
WALE_COLOURS = ((40, 80, 190), (215, 228, 245))


@dataclass
class Raster:
    """Nearest face per pixel (−1 = background), barycentrics there and a shade in [0, 1]."""

    face: np.ndarray  # (H, W) int
    bary: np.ndarray  # (H, W, 3)
    shade: np.ndarray  # (H, W)


def view_basis(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, ...]:
    """(right, up, towards-camera) unit vectors of an orthographic camera."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    c = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.cross([0.0, 0.0, 1.0], c)
    right /= np.linalg.norm(right)
    return right, np.cross(c, right), c


def rasterise(mesh: Mesh, size: int, azimuth: float, elevation: float) -> Raster:
    right, up, cam = view_basis(azimuth, elevation)
    p = mesh.vertices
    sx, sy, depth = p @ right, p @ up, -(p @ cam)
    span = max(np.ptp(sx), np.ptp(sy), DIVISOR_FLOOR)
    s = 0.9 * size / span
    x = (sx - 0.5 * (sx.max() + sx.min())) * s + 0.5 * size
    y = 0.5 * size - (sy - 0.5 * (sy.max() + sy.min())) * s
    H = W = size
    zbuf = np.full(H * W, np.inf)
    fbuf = np.full(H * W, -1, dtype=np.int64)
    bbuf = np.zeros((H * W, 3))
    F = mesh.faces
    fx, fy = x[F], y[F]
    x0 = np.clip(np.ceil(fx.min(1) - 0.5), 0, W).astype(np.int64)
    x1 = np.clip(np.floor(fx.max(1) - 0.5), -1, W - 1).astype(np.int64)
    y0 = np.clip(np.ceil(fy.min(1) - 0.5), 0, H).astype(np.int64)
    y1 = np.clip(np.floor(fy.max(1) - 0.5), -1, H - 1).astype(np.int64)
    w = np.maximum(x1 - x0 + 1, 0)
    n = w * np.maximum(y1 - y0 + 1, 0)
    ends = np.cumsum(n)
    start = 0
    while start < len(F):
        stop = int(np.searchsorted(ends, (ends[start - 1] if start else 0) + CHUNK, "right"))
        stop = max(stop, start + 1)
        _raster_chunk(np.arange(start, stop), n, w, x0, y0, fx, fy, depth[F], W,
                      zbuf, fbuf, bbuf)
        start = stop
    normals, _ = face_normals(mesh)
    facing = normals @ cam
    shade = np.zeros(H * W)
    hit = fbuf >= 0
    lum = 0.35 + 0.65 * np.abs(facing[fbuf[hit]])
    shade[hit] = np.where(facing[fbuf[hit]] >= 0, lum, 0.6 * lum)
    return Raster(fbuf.reshape(H, W), bbuf.reshape(H, W, 3), shade.reshape(H, W))


def _raster_chunk(faces, n, w, x0, y0, fx, fy, fz, W, zbuf, fbuf, bbuf) -> None:
    counts = n[faces]
    total = int(counts.sum())
    if total == 0:
        return
    f = np.repeat(faces, counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    idx = np.arange(total) - first
    px = x0[f] + idx % w[f] + 0.5
    py = y0[f] + idx // w[f] + 0.5
    ax, ay = fx[f, 0], fy[f, 0]
    bx, by = fx[f, 1] - ax, fy[f, 1] - ay
    cx, cy = fx[f, 2] - ax, fy[f, 2] - ay
    qx, qy = px - ax, py - ay
    den = bx * cy - by * cx
    ok = np.abs(den) > DEGENERATE_AREA
    den = np.where(ok, den, 1.0)
    l1 = (qx * cy - qy * cx) / den
    l2 = (bx * qy - by * qx) / den
    l0 = 1.0 - l1 - l2
    eps = -EDGE_SLACK
    inside = ok & (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    pid = (py - 0.5).astype(np.int64) * W + (px - 0.5).astype(np.int64)
    z = l0 * fz[f, 0] + l1 * fz[f, 1] + l2 * fz[f, 2]
    sel = np.nonzero(inside)[0]
    if len(sel) == 0:
        return
    order = sel[np.lexsort((z[sel], pid[sel]))]
    keep = order[np.r_[True, pid[order][1:] != pid[order][:-1]]]  # nearest per pixel
    closer = z[keep] < zbuf[pid[keep]]
    keep = keep[closer]
    tgt = pid[keep]
    zbuf[tgt] = z[keep]
    fbuf[tgt] = f[keep]
    bbuf[tgt] = np.clip(np.column_stack([l0[keep], l1[keep], l2[keep]]), 0.0, 1.0)


def _colour(r: Raster, tex: FaceTexture, colours) -> np.ndarray:
    img = np.empty(r.face.shape + (3,))
    img[:] = BACKGROUND
    hit = r.face >= 0
    on = in_stripe(tex, r.face[hit], r.bary[hit])
    base = np.where(on[:, None], np.array(colours[0], float), np.array(colours[1], float))
    img[hit] = base * r.shade[hit][:, None]
    return img


def render_stripes(mesh: Mesh, course: FaceTexture, wale: FaceTexture, size: int = 480
                   ) -> np.ndarray:
    """(2·size, 2·size, 3) uint8 picture: columns course | wale, rows front | back."""
    rows = []
    for az in VIEW_AZIMUTHS:
        r = rasterise(mesh, size, az, VIEW_ELEVATION)
        rows.append(np.concatenate([_colour(r, course, COURSE_COLOURS),
                                    _colour(r, wale, WALE_COLOURS)], axis=1))
    return np.clip(np.concatenate(rows, axis=0), 0, 255).astype(np.uint8)


def write_stripes_png(path: str | Path, mesh: Mesh, course: FaceTexture, wale: FaceTexture,
                      size: int = 480) -> None:
    from PIL import Image

    Image.fromarray(render_stripes(mesh, course, wale, size), "RGB").save(str(path))
