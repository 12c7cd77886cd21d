"""``stripes.png``: both stripe patterns drawn on the mesh (a small software rasteriser).

Layout: a 2 × 2 grid; columns are the course stripes (red) and the wale stripes (blue), rows a
front and a back view (orthographic, the +z axis up, azimuths ``VIEW_AZIMUTHS``). Each pixel
centre is resolved with a z-buffer to the nearest face and its barycentrics
(``planner.export.raster``, NumPy in bulk), and coloured by
``planner.export.stripes.in_stripe`` at that exact point, so singular faces show the stripe
births and deaths of the interpolant. Shading is Lambert with the light at the eye; faces seen
from behind (the inside of a tube) are drawn darker. Pillow only encodes the PNG.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.dec import face_normals
from planner.export.raster import cover_triangles
from planner.export.stripes import FaceTexture, in_stripe
from planner.export.tolerances import DIVISOR_FLOOR
from planner.mesh.record import Mesh

VIEW_AZIMUTHS = (-60.0, 120.0)  # degrees about +z
VIEW_ELEVATION = 20.0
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


def rasterise(mesh: Mesh, size: int, azimuth: float, elevation: float, *,
              normals: np.ndarray | None = None) -> Raster:
    """One view of ``mesh`` on a ``size`` square (``planner.export.raster`` z-buffer);
    ``normals`` are the unit face normals when the caller already has them."""
    right, up, cam = view_basis(azimuth, elevation)
    p = mesh.vertices
    sx, sy, depth = p @ right, p @ up, -(p @ cam)
    span = max(np.ptp(sx), np.ptp(sy), DIVISOR_FLOOR)
    s = 0.9 * size / span
    x = (sx - 0.5 * (sx.max() + sx.min())) * s + 0.5 * size
    y = 0.5 * size - (sy - 0.5 * (sy.max() + sy.min())) * s
    F = mesh.faces
    cov = cover_triangles(x[F], y[F], depth[F], size, size, bary=True)
    if normals is None:
        normals, _ = face_normals(mesh)
    facing = normals @ cam
    shade = np.zeros(cov.face.shape)
    hit = cov.face >= 0
    toward = facing[cov.face[hit]]
    lum = 0.35 + 0.65 * np.abs(toward)
    shade[hit] = np.where(toward >= 0, lum, 0.6 * lum)
    return Raster(cov.face, cov.bary, shade)


def _colour(r: Raster, hit: np.ndarray, tex: FaceTexture, colours) -> np.ndarray:
    """One panel as uint8: the stripe colour times the shade where ``hit`` (flat pixel ids)."""
    img = np.empty((r.face.size, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    face = r.face.reshape(-1)[hit]
    on = in_stripe(tex, face, r.bary.reshape(-1, 3)[hit])
    base = np.array(colours, dtype=float)[np.where(on, 0, 1)]
    img[hit] = np.clip(base * r.shade.reshape(-1)[hit][:, None], 0, 255).astype(np.uint8)
    return img.reshape(r.face.shape + (3,))


def render_stripes(mesh: Mesh, course: FaceTexture, wale: FaceTexture, size: int = 480
                   ) -> np.ndarray:
    """(2·size, 2·size, 3) uint8 picture: columns course | wale, rows front | back."""
    rows = []
    normals, _ = face_normals(mesh)  # once for both views
    for az in VIEW_AZIMUTHS:
        r = rasterise(mesh, size, az, VIEW_ELEVATION, normals=normals)
        hit = np.flatnonzero(r.face.reshape(-1) >= 0)
        rows.append(np.concatenate([_colour(r, hit, course, COURSE_COLOURS),
                                    _colour(r, hit, wale, WALE_COLOURS)], axis=1))
    return np.concatenate(rows, axis=0)


def write_stripes_png(path: str | Path, mesh: Mesh, course: FaceTexture, wale: FaceTexture,
                      size: int = 480) -> None:
    from PIL import Image

    Image.fromarray(render_stripes(mesh, course, wale, size), "RGB").save(str(path))
