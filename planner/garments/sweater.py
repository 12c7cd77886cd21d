"""A sweater: body from the waist (the opening, where knitting starts) up to the armpits, where
it splits into the left sleeve, the yoke and the right sleeve; the yoke narrows to the neck.
Knitting ends at the neck and at both cuffs. The body's width is along x, its depth along y,
the waist at z = 0; the sleeves leave sideways and slope down (a garment laid flat)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from planner.garments.builder import MeshBuilder, Ring, half_axes, segment
from planner.garments.catalogue import Garment, Param, Shape, period_params

UP = np.array([0.0, 0.0, 1.0])
SIDE = np.array([1.0, 0.0, 0.0])
DEPTH = 0.6  # body depth / width

PARAMS = (
    Param("chest_circumference", 900.0, "mm", "around the chest", 300.0, 1600.0),
    Param("body_length", 380.0, "mm", "waist to the armpits", 100.0, 900.0),
    Param("yoke_length", 160.0, "mm", "armpits to the neck", 40.0, 400.0),
    Param("neck_circumference", 420.0, "mm", "around the neck opening", 200.0, 800.0),
    Param("sleeve_length", 450.0, "mm", "armpit to the cuff", 50.0, 900.0),
    Param("arm_circumference", 300.0, "mm", "around the upper arm", 100.0, 600.0),
    Param("wrist_circumference", 190.0, "mm", "around the cuff", 80.0, 400.0),
    Param("edge", 24.0, "mm", "mesh edge length", 8.0, 100.0),
    *period_params(16.0, 16.0),
)


def _sleeve(b: MeshBuilder, ring: Ring, outward: np.ndarray, v: Mapping[str, float]) -> Ring:
    r_arm = v["arm_circumference"] / (2 * math.pi)
    r_wrist = v["wrist_circumference"] / (2 * math.pi)
    # up out of the armhole, then turn outward and down to slope like a laid-flat sleeve
    ring = segment(b, ring, UP, outward, 1.5 * r_arm, 0.0, (r_arm, r_arm), recount=False)
    bend = math.radians(120)
    turn = bend * 1.6 * r_arm  # centreline radius 1.6 r: the inside of the turn keeps 0.6 r
    ring = segment(b, ring, UP, outward, turn, bend, (r_arm, r_arm), recount=True)
    rest = max(v["sleeve_length"] - turn, b.edge)
    return segment(b, ring, ring.direction, UP, rest, 0.0, (r_wrist, r_wrist), recount=True)


def build(v: Mapping[str, float]) -> Shape:
    b = MeshBuilder(v["edge"])
    body = half_axes(v["chest_circumference"], DEPTH)
    waist = np.zeros(3)
    ring = b.ring(waist, UP, SIDE, (body[0] * 0.95, body[1] * 0.95))
    ring = segment(b, ring, UP, SIDE, v["body_length"], 0.0, body, recount=False)
    r_arm = v["arm_circumference"] / (2 * math.pi)
    left, rest = b.split(ring, -body[0] + 2 * r_arm)
    rest = segment(b, rest, UP, SIDE, b.edge, 0.0, rest.radii, recount=False)
    x_right = float(np.dot(ring.centre - rest.centre, ring.e1)) + body[0] - 2 * r_arm
    yoke, right = b.split(rest, x_right)
    cuff_left = _sleeve(b, left, -SIDE, v)
    cuff_right = _sleeve(b, right, SIDE, v)
    r_neck = v["neck_circumference"] / (2 * math.pi)
    yoke = segment(b, yoke, UP, SIDE, 1.5 * b.edge, 0.0, yoke.radii, recount=False)
    length = max(v["yoke_length"] - 1.5 * b.edge, b.edge)
    # the yoke's centre drifts back over the body's centre line as it narrows
    neck = segment(b, yoke, UP + (ring.centre - yoke.centre) * np.array([1, 1, 0]) / length,
                   SIDE, length, 0.0, (r_neck, r_neck * 0.85), recount=True)
    b.smooth(6)
    return Shape(b.vertices, b.faces, (waist,), (neck.centre, cuff_left.centre,
                                                 cuff_right.centre), ())


GARMENT = Garment("sweater", "a sweater: body, two sleeves, yoke and neck; knit from the waist "
                  "to the neck and both cuffs", PARAMS, build)
