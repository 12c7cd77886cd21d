"""A mitten and a five-fingered glove: a cuff (the opening, where knitting starts), the palm, a
thumb that branches off the side, and the hand closed at its tip (mitten) or split at the
knuckles into four fingers (glove). Knitting ends at every closed tip. The hand lies in the x-z
plane (its width along x, the thumb on +x), the cuff at z = 0."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from planner.garments.builder import MeshBuilder, Ring, half_axes, segment
from planner.garments.catalogue import Garment, Param, Shape, period_params

UP = np.array([0.0, 0.0, 1.0])
SIDE = np.array([1.0, 0.0, 0.0])
FLAT = 0.45  # hand thickness / width

COMMON = (
    Param("wrist_circumference", 170.0, "mm", "around the wrist (the cuff)", 60.0, 400.0),
    Param("cuff_length", 60.0, "mm", "cuff to the base of the thumb", 10.0, 300.0),
    Param("hand_circumference", 200.0, "mm", "around the palm at the knuckles", 80.0, 450.0),
    Param("thumb_length", 60.0, "mm", "base of the thumb to its tip", 20.0, 150.0),
    Param("thumb_circumference", 70.0, "mm", "around the thumb", 30.0, 150.0),
)


def _ellipse(circumference: float) -> tuple[float, float]:
    """Half axes (width, thickness) of a hand cross-section with that circumference."""
    return half_axes(circumference, FLAT)


def _palm(b: MeshBuilder, v: Mapping[str, float]) -> tuple[Ring, Ring, np.ndarray]:
    """Cuff → palm with the thumb's base; returns (hand ring, thumb ring, cuff centre)."""
    r_wrist = v["wrist_circumference"] / (2 * np.pi)
    cuff = np.zeros(3)
    ring = b.ring(cuff, UP, SIDE, (r_wrist * 1.1, r_wrist * 0.9))
    ring = segment(b, ring, UP, SIDE, v["cuff_length"], 0.0, _ellipse(v["wrist_circumference"]))
    hand = _ellipse(v["hand_circumference"])
    r_thumb = v["thumb_circumference"] / (2 * np.pi)
    # the palm at the thumb's base holds the hand and the thumb side by side
    gusset = (hand[0] + 1.2 * r_thumb, hand[1])
    # widen on the thumb's side only: the little-finger edge stays straight
    ring = segment(b, ring, UP, SIDE, 3 * r_thumb, 0.0, gusset,
                   drift=(gusset[0] - _ellipse(v["wrist_circumference"])[0]) * SIDE)
    hand_ring, thumb_ring = b.split(ring, gusset[0] - 2.2 * r_thumb)
    return hand_ring, thumb_ring, cuff


def _thumb(b: MeshBuilder, ring: Ring, v: Mapping[str, float]) -> int:
    r = v["thumb_circumference"] / (2 * np.pi)
    ring = segment(b, ring, UP, SIDE, 1.5 * r, 0.0, (r, r))  # ease into a round tube
    ring = segment(b, ring, ring.direction, SIDE, max(v["thumb_length"] - 2.5 * r, b.edge),
                 np.radians(25), (r * 0.95, r * 0.95))
    return b.cap(ring)


MITTEN_PARAMS = (*COMMON,
                 Param("hand_length", 110.0, "mm", "base of the thumb to the mitten's tip",
                       30.0, 300.0),
                 Param("edge", 8.0, "mm", "mesh edge length", 2.0, 40.0),
                 *period_params(4.0, 4.0))


def build_mitten(v: Mapping[str, float]) -> Shape:
    b = MeshBuilder(v["edge"])
    hand, thumb, cuff = _palm(b, v)
    width = _ellipse(v["hand_circumference"])
    hand = segment(b, hand, UP, SIDE, 2 * b.edge, 0.0, width)
    hand = segment(b, hand, UP, SIDE, max(v["hand_length"] - 2 * b.edge - width[0], b.edge), 0.0,
                 (width[0] * 0.95, width[1]))
    tips = (b.cap(hand, length=width[0]), _thumb(b, thumb, v))
    b.smooth(6)
    return Shape(b.vertices, b.faces, (cuff,), (), tips)


GLOVE_PARAMS = (*COMMON,
                Param("palm_length", 75.0, "mm", "base of the thumb to the knuckles", 20.0,
                      250.0),
                Param("finger_length", 75.0, "mm", "middle finger, knuckle to tip (the others "
                      "in proportion)", 30.0, 150.0),
                Param("finger_circumference", 62.0, "mm", "around a finger", 30.0, 120.0),
                Param("edge", 6.0, "mm", "mesh edge length", 2.0, 30.0),
                *period_params(4.0, 4.0))
FINGERS = (("little", 0.75), ("ring", 0.93), ("middle", 1.0), ("index", 0.92))  # along +x


def build_glove(v: Mapping[str, float]) -> Shape:
    b = MeshBuilder(v["edge"])
    hand, thumb, cuff = _palm(b, v)
    r_f = v["finger_circumference"] / (2 * np.pi)
    knuckles = (4 * r_f * 1.05, max(r_f * 1.05, _ellipse(v["hand_circumference"])[1]))
    hand = segment(b, hand, UP, SIDE, max(v["palm_length"], 2 * b.edge), 0.0, knuckles)
    tips = [_thumb(b, thumb, v)]
    rest = hand
    for i, (_, share) in enumerate(FINGERS):
        if i < len(FINGERS) - 1:
            # seam between this finger and the next, in the hand's frame
            x_seam = float(np.dot(hand.centre - rest.centre, hand.e1)) - knuckles[0] \
                + 2 * knuckles[0] * (i + 1) / len(FINGERS)
            finger, rest = b.split(rest, x_seam)
        else:
            finger = rest
        spread = np.radians((i - 1.5) * 6.0)  # fingers fan out a little
        finger = segment(b, finger, UP, SIDE, 1.5 * r_f, 0.0, (r_f, r_f))
        length = max(share * v["finger_length"] - 2.5 * r_f, b.edge)
        finger = segment(b, finger, finger.direction, SIDE if spread > 0 else -SIDE, length,
                       abs(spread), (r_f * 0.92, r_f * 0.92))
        tips.append(b.cap(finger))
        if i < len(FINGERS) - 1:
            rest = segment(b, rest, UP, SIDE, b.edge, 0.0, rest.radii)
    b.smooth(6)
    return Shape(b.vertices, b.faces, (cuff,), (), tuple(tips))


MITTEN = Garment("mitten", "a mitten: cuff, palm, thumb; knit from the cuff to both tips",
                 MITTEN_PARAMS, build_mitten)
GLOVE = Garment("glove", "a glove with five fingers; knit from the cuff to the five fingertips",
                GLOVE_PARAMS, build_glove)
