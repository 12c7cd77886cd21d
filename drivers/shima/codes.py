"""Numeric codes of the SWG ``.dat`` (dat-format.md §2.5-2.7): pixel colours and option values.

Conventions: racking ``R`` follows ``planner.knitout.program`` (back needle ``b n`` faces
``f (n + R)``); an option line is named ``L1``..``L20`` (left block) or ``R1``..``R20`` (right
block) and stored here as ``("L", o)`` / ``("R", o)``. Every ``*_code`` function has an inverse
``*_from_code`` and the pair is an identity on the valid range (tests/test_dat_codes.py).
"""

from __future__ import annotations

import math

# --- needle-area colours (§2.5) -------------------------------------------------------------
EMPTY = 0
KNIT_F, KNIT_B = 51, 52
TUCK_F, TUCK_B = 11, 12
KNIT_FB = 3  # knit front + knit back in one slot (quarter pitch)
KNIT_F_TUCK_B, TUCK_F_KNIT_B, TUCK_FB = 41, 42, 88
MISS_F, MISS_B = 216, 217
SOFT_MISS = 16  # carrier-only move: kickbacks, out / release / carriage-move rows
XFER_F, XFER_B = 20, 30  # transfer front -> back / back -> front
SPLIT_F, SPLIT_B = 101, 102
STOP_MARK = 13
WIDTH_LINE = 1

#: (front op, back op) -> colour of one quarter-pitch slot holding both (knit / tuck only).
PAIR_COLOUR = {
    ("knit", "knit"): KNIT_FB,
    ("knit", "tuck"): KNIT_F_TUCK_B,
    ("tuck", "knit"): TUCK_F_KNIT_B,
    ("tuck", "tuck"): TUCK_FB,
}
PAIR_OPS = {colour: ops for ops, colour in PAIR_COLOUR.items()}
#: (op, on the back bed) -> colour of a slot holding that one operation, and the inverse.
SINGLE_COLOUR = {
    ("knit", False): KNIT_F, ("knit", True): KNIT_B,
    ("tuck", False): TUCK_F, ("tuck", True): TUCK_B,
    ("miss", False): MISS_F, ("miss", True): MISS_B,
}
SINGLE_OPS = {colour: key for key, colour in SINGLE_COLOUR.items()}

# --- option values (§2.6) --------------------------------------------------------------------
DIR_RIGHT, DIR_LEFT, DIR_NONE = 6, 7, 1
DIRECTION_CODE = {"+": DIR_RIGHT, "-": DIR_LEFT, None: DIR_NONE}
CODE_DIRECTION = {code: d for d, code in DIRECTION_CODE.items()}
RACK_LEFT, RACK_RIGHT = 10, 11  # L4
PAUSE = 20  # L7
SPLIT_ROW, AMISS_ROW = 10, 20  # L12
TO_SLIDERS, FROM_SLIDERS = 1, 3  # L13
NO_CARRIER = 255  # R3 on knit rows without yarn (drops, fixed rows)
KNIT_CANCEL, CARRIAGE_MOVE = 1, 2  # R5
DROP_DETECTION = 11  # R7
IGNORE_LINKS = 1  # R9
PRESSER_ON = 101  # R11
XFER_STITCH_APPLIES = 100  # R13
HOOK_IN, HOOK_OUT, HOOK_RELEASE = 10, 20, 90  # R15
GRIPPER_OUT = 100  # R10 = carrier code + 100 takes the yarn out to the gripper

CARRIER_NAMES = tuple(str(c) for c in range(1, 11))


def racking_code(racking: float) -> tuple[int, int, int]:
    """Racking -> (L2 pitches, L3 quarter flag, L4 side). ``R`` is integer or integer + 0.25."""
    whole = math.floor(racking)
    quarter = 1 if racking != whole else 0
    if racking >= 1:
        return whole - 1, quarter, RACK_RIGHT
    return -whole, quarter, RACK_LEFT


def racking_from_code(pitches: int, quarter: int, side: int) -> float:
    """Inverse of ``racking_code``."""
    whole = pitches + 1 if side == RACK_RIGHT else -pitches
    return whole + 0.25 * quarter


def carrier_code(carriers: tuple[str, ...]) -> int:
    """One carrier c -> c; two -> their digits, leading first, with 10 spelt "10" when it
    leads or follows 1 and "0" otherwise: (3, 4) -> 34, (3, 10) -> 30, (1, 10) -> 110,
    (10, 3) -> 103. Callers have checked there are one or two distinct names "1".."10"."""
    if len(carriers) == 1:
        return int(carriers[0])
    first, second = carriers
    if second == "10" and first != "1":
        return int(first + "0")
    return int(first + second)


def _pair_table() -> dict[int, tuple[str, ...]]:
    table: dict[int, tuple[str, ...]] = {int(c): (c,) for c in CARRIER_NAMES}
    for a in CARRIER_NAMES:
        for b in CARRIER_NAMES:
            if a != b:
                code = carrier_code((a, b))
                assert code not in table, (a, b, code)  # the spelling rule is unambiguous
                table[code] = (a, b)
    return table


CODE_CARRIERS: dict[int, tuple[str, ...]] = _pair_table()


def carriers_from_code(code: int) -> tuple[str, ...] | None:
    """Inverse of ``carrier_code``; ``None`` if ``code`` names no carrier set."""
    return CODE_CARRIERS.get(code)


def speed_code(speed: int) -> int:
    """Speed number 0 (default) or 1..15 -> L5/L6 value 0 or 11..25."""
    return speed + 10 if speed else 0


def speed_from_code(code: int) -> int | None:
    """Inverse of ``speed_code``; ``None`` for a value that is no speed."""
    if code == 0:
        return 0
    if 11 <= code <= 25:
        return code - 10
    return None


#: knitout ``stitch L T`` (leading, stitch) -> SWG stitch number (dat-format.md §1.6).
STITCH_TABLE: dict[tuple[float, float], int] = {
    pair: number for number, pair in enumerate(
        [(-10, 10), (0, 10), (10, 10), (5, 15), (10, 15), (15, 15), (10, 20), (15, 20),
         (20, 20), (15, 25), (20, 25), (25, 25), (25, 30), (25, 35), (25, 40), (25, 45),
         (25, 50), (25, 55), (25, 60), (25, 65)], start=81)
}
