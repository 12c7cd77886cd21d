"""Raster layout of a ``.dat`` (dat-format.md §2.2-2.4, §2.8): passes ↔ a height × width image.

Coordinates: ``img[y, x]`` with ``y = 0`` the bottom row (knitted first) and ``x = 0`` the left
edge. With ``n`` needle columns and ``P`` passes the image is ``(P + 19) × (n + 110)``:

* x: option ``Lo`` value at ``50 - 2o``, marker at ``51 - 2o``; needle slot ``min_slot + i`` at
  ``55 + i``; option ``Ro`` marker at ``58 + n + 2o``, value at ``59 + n + 2o``. Markers hold
  ``o`` except L1/R1, which hold the direction code (6 right, 7 left, 1 none).
* y: rows 0-4 blank; 5-7 the fixed start rows; ``8 .. 7 + P`` one row per pass; ``8 + P ..
  10 + P`` the fixed finishing rows; ``11 + P`` blank; ``12 + P`` the width line (colour 1 from
  x = 50 to 59 + n) with the position code's low part (``p mod 100``) at x = 48; ``13 + P`` the
  high part (``p // 100``) at x = 48; ``14 + P .. 18 + P`` blank.
* Colour 13 marks where the carriage stops, just left and right of a row's outermost slots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drivers.shima import codes
from drivers.shima.errors import DatFormatError
from drivers.shima.formation import FIXED_ROWS, LEFT, Formation
from drivers.shima.passes import Pass

MARGIN = 110
NEEDLE_X = 55
FIRST_PASS_ROW = 8
OPTIONS = 20
POSITION_X = 48


def left_value_x(o: int) -> int:
    return 50 - 2 * o


def right_value_x(o: int, n: int) -> int:
    return 59 + n + 2 * o


@dataclass(frozen=True)
class FixedRow:
    """A start or finishing row: one colour across all slots, with its direction."""

    colour: int
    direction: str
    left: tuple[tuple[int, int], ...] = ((4, codes.RACK_LEFT),)
    right: tuple[tuple[int, int], ...] = ((3, codes.NO_CARRIER), (9, codes.IGNORE_LINKS))


PREAMBLE = (FixedRow(codes.MISS_F, "+"), FixedRow(codes.KNIT_F, "-"), FixedRow(codes.KNIT_B, "+"))
POSTAMBLE = (
    FixedRow(codes.KNIT_F, "-"),
    FixedRow(codes.KNIT_B, "+"),
    FixedRow(codes.KNIT_FB, "-", left=((3, 1), (4, codes.RACK_LEFT)),
             right=((3, codes.NO_CARRIER), (7, codes.DROP_DETECTION), (9, codes.IGNORE_LINKS))),
)


def draw(formation: Formation) -> np.ndarray:
    """The raster of ``formation`` (uint8, ``img[0]`` the bottom row)."""
    n = formation.needles
    passes = formation.passes
    p_count = len(passes)
    height, width = p_count + FIXED_ROWS, n + MARGIN
    img = np.zeros((height, width), dtype=np.uint8)
    first, last = 5, 11 + p_count  # rows with option markers
    for o in range(2, OPTIONS + 1):
        img[first:last, 51 - 2 * o] = o
        img[first:last, 58 + n + 2 * o] = o
    for i, row in enumerate(PREAMBLE):
        _fixed(img, 5 + i, row, n)
    lo = formation.min_slot
    for i, p in enumerate(passes):
        _pass_row(img, FIRST_PASS_ROW + i, p, n, lo)
    y_end = FIRST_PASS_ROW + p_count
    for i, row in enumerate(POSTAMBLE):
        _fixed(img, y_end + i, row, n)
    if formation.end_side == LEFT:  # the first finishing row goes left: carriage move first
        img[y_end, right_value_x(5, n)] = codes.CARRIAGE_MOVE
    if formation.pause_at_end:
        img[y_end, left_value_x(7)] = codes.PAUSE
    y_width = 12 + p_count
    img[y_width, 50:60 + n] = codes.WIDTH_LINE
    img[y_width, POSITION_X] = formation.position % 100
    img[y_width + 1, POSITION_X] = formation.position // 100
    return img


def _direction(img: np.ndarray, y: int, direction: str | None, n: int) -> None:
    code = codes.DIRECTION_CODE[direction]
    img[y, 49] = code
    img[y, 60 + n] = code


def _fixed(img: np.ndarray, y: int, row: FixedRow, n: int) -> None:
    _direction(img, y, row.direction, n)
    img[y, NEEDLE_X - 1] = codes.STOP_MARK
    img[y, NEEDLE_X:NEEDLE_X + n] = row.colour
    img[y, NEEDLE_X + n] = codes.STOP_MARK
    for o, v in row.left:
        img[y, left_value_x(o)] = v
    for o, v in row.right:
        img[y, right_value_x(o, n)] = v


def _pass_row(img: np.ndarray, y: int, p: Pass, n: int, lo: int) -> None:
    _direction(img, y, p.direction, n)
    xs = np.asarray(p.slots, dtype=np.int64) + (NEEDLE_X - lo)
    img[y, xs] = p.colours
    img[y, xs.min() - 1] = codes.STOP_MARK
    img[y, xs.max() + 1] = codes.STOP_MARK
    left, right = p.options()
    for o, v in left.items():
        img[y, left_value_x(o)] = v
    for o, v in right.items():
        img[y, right_value_x(o, n)] = v


# --- reading -------------------------------------------------------------------------------

@dataclass
class RowView:
    """What a pass or fixed row of a raster holds: direction code, option values (zeros left
    out) and the needle-area pixels as (column, colour) with column 0 = the first slot."""

    y: int
    direction: int
    left: dict[int, int]
    right: dict[int, int]
    columns: np.ndarray
    colours: np.ndarray
    stop_marks: np.ndarray  # columns holding colour 13 (may be -1 or n: the gaps)


@dataclass
class Frame:
    """The layout facts of a raster: needle columns, pass count, position code, rows."""

    needles: int
    passes: int
    position: int
    rows: list[RowView]  # fixed start rows, pass rows, fixed finishing rows (bottom-up)
    pause_at_end: bool = False  # L7 on the first finishing row


def read(img: np.ndarray) -> Frame:
    """Split a raster into its rows; checks the frame (markers, blank rows, width line)."""
    height, width = img.shape
    n = width - MARGIN
    p_count = height - FIXED_ROWS
    if n < 1:
        raise DatFormatError(f"the image is {width} pixels wide; a .dat of this layout has 110 "
                             "option/margin columns plus at least one needle")
    if p_count < 0:
        raise DatFormatError(f"the image is {height} rows high; this layout needs at least "
                             f"{FIXED_ROWS} (blank, fixed and width-line rows)")
    last = 11 + p_count
    _expect_blank(img, list(range(5)) + [last] + list(range(14 + p_count, height)))
    y_width = 12 + p_count
    line = img[y_width].copy()
    position_low = int(line[POSITION_X])
    line[POSITION_X] = 0
    expected = np.zeros(width, dtype=np.uint8)
    expected[50:60 + n] = codes.WIDTH_LINE
    if not np.array_equal(line, expected):
        x = int(np.flatnonzero(line != expected)[0])
        raise DatFormatError(f"width line: pixel x={x} is {line[x]}, expected "
                             f"{expected[x]} (colour 1 from x=50 to {59 + n})", row=y_width)
    high = img[y_width + 1].copy()
    position_high = int(high[POSITION_X])
    high[POSITION_X] = 0
    if high.any() or position_low > 99:
        raise DatFormatError("position code rows hold more than two base-100 digits at x=48",
                             row=y_width + 1 if high.any() else y_width)
    rows = _row_views(img, 5, last, n)
    for row, fixed in zip(rows[:3], PREAMBLE, strict=True):
        _expect_fixed(row, fixed, n, "fixed start row")
    pause_at_end = False
    for i, fixed in enumerate(POSTAMBLE):
        row = rows[3 + p_count + i]
        if i == 0:  # may carry a pause and a carriage move
            pause_at_end = row.left.pop(7, 0) == codes.PAUSE
            if row.right.get(5) == codes.CARRIAGE_MOVE:
                del row.right[5]
        _expect_fixed(row, fixed, n, "fixed finishing row")
    return Frame(n, p_count, position_high * 100 + position_low, rows, pause_at_end)


def _expect_blank(img: np.ndarray, ys: list[int]) -> None:
    for y in ys:
        if img[y].any():
            x = int(np.flatnonzero(img[y])[0])
            raise DatFormatError(f"expected a blank row, found colour {img[y, x]} at x={x}",
                                 row=y)


def _check_row(row: np.ndarray, y: int, n: int) -> None:
    """Markers, direction codes and margins of one pass or fixed row."""
    for o in range(2, OPTIONS + 1):
        for x in (51 - 2 * o, 58 + n + 2 * o):
            if row[x] != o:
                side = "L" if x < NEEDLE_X else "R"
                raise DatFormatError(f"option marker {side}{o} at x={x} is {row[x]}, expected "
                                     f"{o}", row=y)
    if row[49] != row[60 + n] or row[49] not in codes.CODE_DIRECTION:
        raise DatFormatError(f"direction markers L1={row[49]} (x=49) and R1={row[60 + n]} "
                             f"(x={60 + n}) must agree and be 6 (right), 7 (left) or 1 (none)",
                             row=y)
    for x in _margins(n):
        if row[x]:
            raise DatFormatError(f"pixel x={x} lies in a margin and must be 0, is {row[x]}",
                                 row=y)


def _margins(n: int) -> list[int]:
    return [*range(10), *range(50, 54), *range(n + 56, n + 60), *range(100 + n, 110 + n)]


def _row_views(img: np.ndarray, first: int, last: int, n: int) -> list[RowView]:
    """Rows ``first..last-1`` checked at once (numpy); the first bad row is re-checked on its
    own for the message."""
    block = img[first:last]
    options = np.arange(2, OPTIONS + 1)
    marker_x = np.concatenate([51 - 2 * options, 58 + n + 2 * options])
    ok = np.all(block[:, marker_x] == np.concatenate([options, options]), axis=1)
    ok &= block[:, 49] == block[:, 60 + n]
    ok &= np.isin(block[:, 49], list(codes.CODE_DIRECTION))
    ok &= ~np.any(block[:, _margins(n)], axis=1)
    if not ok.all():
        bad = int(np.flatnonzero(~ok)[0])
        _check_row(block[bad], first + bad, n)
    o = np.arange(1, OPTIONS + 1)
    lefts = block[:, 50 - 2 * o].tolist()
    rights = block[:, 59 + n + 2 * o].tolist()
    directions = block[:, 49].tolist()
    views = []
    for i in range(last - first):
        row = block[i]
        area = row[NEEDLE_X - 1:NEEDLE_X + n + 1]
        marks = np.flatnonzero(area == codes.STOP_MARK) - 1
        area = area[1:-1]
        columns = np.flatnonzero((area != 0) & (area != codes.STOP_MARK))
        left = {k + 1: v for k, v in enumerate(lefts[i]) if v}
        right = {k + 1: v for k, v in enumerate(rights[i]) if v}
        views.append(RowView(first + i, directions[i], left, right, columns, area[columns],
                             marks))
    return views


def _expect_fixed(row: RowView, fixed: FixedRow, n: int, what: str) -> None:
    ok = (row.direction == codes.DIRECTION_CODE[fixed.direction]
          and row.left == dict(fixed.left) and row.right == dict(fixed.right)
          and len(row.columns) == n and bool(np.all(row.colours == fixed.colour))
          and list(row.stop_marks) == [-1, n])
    if not ok:
        raise DatFormatError(f"{what} differs from the fixed layout (colour {fixed.colour} "
                             f"{fixed.direction} across all slots, options "
                             f"L{dict(fixed.left)} R{dict(fixed.right)})", row=row.y)
