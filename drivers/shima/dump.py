"""A readable listing of a ``.dat``: every row with its role, needle pixels and option values.

Only the container has to be sound (header and runs); the rows are shown as they are, so the
dump helps find what the decoder objects to.
"""

from __future__ import annotations

import numpy as np

from drivers.shima import codes
from drivers.shima.container import decode_container
from drivers.shima.layout import MARGIN, NEEDLE_X, OPTIONS, left_value_x, right_value_x

ROLES_BOTTOM = {5: "start", 6: "start", 7: "start"}


def _runs(values: np.ndarray) -> str:
    """``col:colour×count`` runs of the non-zero pixels (columns from the first slot)."""
    out = []
    i, n = 0, len(values)
    while i < n:
        j = i
        while j < n and values[j] == values[i]:
            j += 1
        if values[i]:
            count = f"×{j - i}" if j - i > 1 else ""
            out.append(f"{i}:{values[i]}{count}")
        i = j
    return " ".join(out)


def dump_dat(data: bytes) -> str:
    """The listing of ``data`` as text (one line per non-blank row, bottom row first)."""
    img = decode_container(data)
    height, width = img.shape
    n = width - MARGIN
    passes = height - 19
    lines = [f".dat {width} x {height} pixels, {len(data)} bytes"]
    if n < 1 or passes < 0:
        lines.append("not the knitting layout (needs width >= 111 and height >= 19); raw rows:")
        for y in range(height):
            if img[y].any():
                lines.append(f"row {y:5d}  {_runs(img[y])}")
        return "\n".join(lines) + "\n"
    position = int(img[12 + passes, 48]) + 100 * int(img[13 + passes, 48])
    lines.append(f"{n} needle columns (x {NEEDLE_X}..{NEEDLE_X + n - 1}), {passes} passes, "
                 f"position code {position}")
    for y in range(height):
        row = img[y]
        if y in ROLES_BOTTOM:
            role = "start"
        elif 8 <= y < 8 + passes:
            role = f"pass {y - 7}"
        elif 8 + passes <= y < 11 + passes:
            role = "finish"
        elif y == 12 + passes:
            role = "width line"
        elif y == 13 + passes:
            role = "position"
        else:
            role = "blank"
        if role in ("width line", "position", "blank"):
            if row.any():
                lines.append(f"row {y:5d}  {role:<10} {_runs(row)}")
            continue
        direction = codes.CODE_DIRECTION.get(int(row[49]), f"?{row[49]}")
        arrow = {"+": "right", "-": "left", None: "none"}.get(direction, str(direction))
        area = row[NEEDLE_X - 1:NEEDLE_X + n + 1]
        left = " ".join(f"L{o}={row[left_value_x(o)]}" for o in range(1, OPTIONS + 1)
                        if row[left_value_x(o)])
        right = " ".join(f"R{o}={row[right_value_x(o, n)]}" for o in range(1, OPTIONS + 1)
                         if row[right_value_x(o, n)])
        lines.append(f"row {y:5d}  {role:<10} {arrow:<5} needles [{_runs(area[1:-1])}]"
                     f"{' stop-left' if area[0] else ''}{' stop-right' if area[-1] else ''}"
                     f"  {left} | {right}")
    return "\n".join(lines) + "\n"
