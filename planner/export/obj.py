"""``stripes.obj`` + ``stripes.mtl`` + ``stripes_texture.png``: the stripes in any mesh viewer.

Each face corner gets the texture coordinate ``(u, v) = (A_m / P_c, B_m / P_w)``: its lifted
course and wale values in periods (``planner.export.stripes``), so within a face u and v are
continuous and across an edge they differ by whole periods, which a repeating texture hides.
The texture (``TEXTURE_SIZE`` square) is red where ``u mod 1 < ½`` (course stripe) and darkened
where ``v mod 1 < ½`` (wale stripe). Viewers interpolate u, v linearly, so singular faces show a
seam on one edge; ``stripes.png`` draws them exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.export.stripes import FaceTexture
from planner.mesh.record import Mesh

TEXTURE_SIZE = 256


def stripe_texture_image(size: int = TEXTURE_SIZE) -> np.ndarray:
    t = (np.arange(size) + 0.5) / size
    course = t[None, :] < 0.5  # u along the image width
    wale = t[::-1, None] < 0.5  # v up the image (row 0 is the top, v = 1)
    base = np.where(course[..., None], np.array([200.0, 40, 40]), np.array([245.0, 220, 205]))
    img = np.where(wale[..., None], base * 0.72, base)
    return img.astype(np.uint8)


def write_stripes_obj(path: str | Path, mesh: Mesh, course: FaceTexture, wale: FaceTexture
                      ) -> list[Path]:
    """Write the OBJ and its .mtl and texture beside it; returns the three paths."""
    from PIL import Image

    path = Path(path)
    mtl = path.with_suffix(".mtl")
    png = path.with_name(path.stem + "_texture.png")
    Image.fromarray(stripe_texture_image(), "RGB").save(str(png))
    mtl.write_text("newmtl stripes\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\n"
                   f"map_Kd {png.name}\n")
    u = (course.corners / course.period).reshape(-1)
    v = (wale.corners / wale.period).reshape(-1)
    lines = [f"# stripes: u = course value / P_c = {course.period:g}, "
             f"v = wale value / P_w = {wale.period:g}", f"mtllib {mtl.name}", "o stripes"]
    # Python floats (tolist) format several times faster than numpy scalars
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices.tolist()]
    lines += [f"vt {a:.9g} {b:.9g}" for a, b in zip(u.tolist(), v.tolist(), strict=True)]
    lines.append("usemtl stripes")
    F = mesh.faces + 1
    t = np.arange(1, 3 * mesh.n_faces + 1).reshape(-1, 3)
    lines += [f"f {a}/{ta} {b}/{tb} {c}/{tc}"
              for (a, b, c), (ta, tb, tc) in zip(F.tolist(), t.tolist(), strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return [path, mtl, png]
