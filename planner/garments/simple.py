"""Garments that are one tube: a sleeve (open at both ends) and a beanie hat (open at the brim,
closed at the crown)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from planner.garments.builder import MeshBuilder, arc_path
from planner.garments.catalogue import Garment, Param, Shape, period_params

SLEEVE_PARAMS = (
    Param("length", 90.0, "mm", "wrist to shoulder along the centreline", 20.0, 900.0),
    Param("wrist_circumference", 88.0, "mm", "around the wrist (loop where knitting starts)",
          30.0, 500.0),
    Param("top_circumference", 138.0, "mm", "around the shoulder end", 30.0, 800.0),
    Param("bend", 25.0, "degrees", "how far the sleeve bends along its length", 0.0, 120.0),
    Param("edge", 4.4, "mm", "mesh edge length around the wrist", 1.0, 60.0),
    *period_params(4.0, 4.0),
)


def build_sleeve(v: Mapping[str, float]) -> Shape:
    """The demo's sleeve (``station/data/sleeve.obj`` is this with the defaults): rings
    widening quadratically from the wrist to the shoulder along an arc in the x-z plane."""
    b = MeshBuilder(v["edge"])
    r_wrist = v["wrist_circumference"] / (2 * math.pi)
    r_top = v["top_circumference"] / (2 * math.pi)
    around = b.count_for(r_wrist, r_wrist)
    spacing = 1.6 * v["edge"]  # rings a little farther apart than the edges around
    rings = max(3, round(v["length"] / spacing) + 1)
    up, side = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    wrist = np.zeros(3)
    ring = b.ring(wrist, up, side, (r_wrist, r_wrist), count=around)
    path = arc_path(wrist, up, side, v["length"], math.radians(v["bend"]), rings - 1)
    s = np.linspace(0.0, 1.0, rings)[1:]
    r = r_wrist + (r_top - r_wrist) * s * s
    top = b.sweep(ring, path, np.column_stack([r, r]), blend=0)
    return Shape(b.vertices, b.faces, (wrist,), (top.centre,), ())


HAT_PARAMS = (
    Param("head_circumference", 560.0, "mm", "around the head at the brim", 200.0, 800.0),
    Param("height", 210.0, "mm", "brim to crown", 60.0, 400.0),
    Param("crown", 0.8, "× radius", "depth of the rounded crown", 0.2, 1.5),
    Param("edge", 16.0, "mm", "mesh edge length", 4.0, 60.0),
    *period_params(10.0, 10.0),
)


def build_hat(v: Mapping[str, float]) -> Shape:
    b = MeshBuilder(v["edge"])
    r = v["head_circumference"] / (2 * math.pi)
    up, side = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    brim = np.zeros(3)
    ring = b.ring(brim, up, side, (r, r * 0.92))
    crown = min(v["crown"] * r, 0.9 * v["height"])
    straight = v["height"] - crown
    n = max(2, round(straight / b.edge))
    f = np.linspace(0, 1, n + 1)[1:, None]
    radii = np.array([r, r * 0.92]) * (1 - 0.06 * f)  # a slight taper toward the crown
    ring = b.sweep(ring, arc_path(brim, up, side, straight, 0.0, n), radii)
    tip = b.cap(ring, length=crown)
    b.smooth(3)
    return Shape(b.vertices, b.faces, (brim,), (), (tip,))


SLEEVE = Garment("sleeve", "a sleeve: open tube, wrist to shoulder (the demo's mesh)",
                 SLEEVE_PARAMS, build_sleeve)
HAT = Garment("hat", "a beanie: knit from the brim to the crown", HAT_PARAMS, build_hat)
