"""A sock: leg from the cuff (the opening, where knitting starts) down to the heel, a 90° heel
turn, the foot, and a rounded toe closed at its tip (where knitting ends)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from planner.garments.builder import MeshBuilder, arc_path
from planner.garments.catalogue import Garment, Param, Shape, period_params

PARAMS = (
    Param("leg_length", 160.0, "mm", "cuff to the back of the heel", 40.0, 600.0),
    Param("foot_length", 230.0, "mm", "back of the heel to the toe tip", 60.0, 400.0),
    Param("leg_circumference", 210.0, "mm", "around the leg", 60.0, 600.0),
    Param("foot_circumference", 220.0, "mm", "around the foot", 60.0, 600.0),
    Param("edge", 12.0, "mm", "mesh edge length", 2.0, 60.0),
    *period_params(6.0, 6.0),
)


def build(v: Mapping[str, float]) -> Shape:
    b = MeshBuilder(v["edge"])
    r_leg = v["leg_circumference"] / (2 * np.pi)
    r_foot = v["foot_circumference"] / (2 * np.pi)
    down, forward = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    cuff = np.array([0.0, 0.0, v["leg_length"]])
    ring = b.ring(cuff, down, forward, (r_leg, r_leg))
    heel_radius = 1.2 * r_foot  # the bend's centreline radius
    leg = max(v["leg_length"] - r_leg - heel_radius, b.edge)
    n = max(2, round(leg / b.edge))
    ring = b.sweep(ring, arc_path(cuff, down, forward, leg, 0.0, n), np.full((n, 2), r_leg))
    # heel: a quarter turn, widening from the leg to the foot
    turn = 0.5 * np.pi * heel_radius
    n = max(3, round(turn / b.edge))
    path = arc_path(ring.centre, down, forward, turn, 0.5 * np.pi, n)
    r = np.linspace(r_leg, r_foot, n + 1)[1:]
    ring = b.sweep(ring, path, np.column_stack([r, r * 0.92]))
    foot = max(v["foot_length"] - heel_radius - 2 * r_foot, b.edge)
    n = max(2, round(foot / b.edge))
    ring = b.sweep(ring, arc_path(ring.centre, forward, down, foot, 0.0, n),
                   np.tile([r_foot, r_foot * 0.92], (n, 1)))
    tip = b.cap(ring, length=1.2 * r_foot)
    b.smooth(4)
    return Shape(b.vertices, b.faces, (cuff,), (), (tip,))


GARMENT = Garment("sock", "a sock: leg, heel turn, foot, toe; knit from the cuff to the toe tip",
                  PARAMS, build)
