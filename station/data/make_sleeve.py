"""Writes ``sleeve.obj``, the demo's bundled mesh: the ``sleeve`` garment with its default
measurements (``planner.garments.simple``: a child's sleeve, 90 mm along a centreline bent
through 25°, 88 mm around the wrist (loop 0) to 138 mm at the shoulder end (loop 1), 14 rings of
20 vertices, 520 triangles). Generated geometry (no third-party data; the project's licence).
Run ``python -m station.data.make_sleeve`` to regenerate it; ``tests/test_garments.py`` checks
that the bundled file is what this writes.
"""

from __future__ import annotations

from pathlib import Path

from planner.garments import make_garment

HERE = Path(__file__).resolve().parent


def sleeve_text() -> str:
    return make_garment("sleeve").obj_text()


def write_obj(path: Path) -> None:
    path.write_text(sleeve_text(), encoding="utf-8")


if __name__ == "__main__":
    write_obj(HERE / "sleeve.obj")
