"""Finishing a tube whose loops all belong to top nodes, so the last courses do not unravel.

* **Bind-off** (default): a chain round the tube in yarn order. Each loop is knit, its new
  loop moved onto the next loop's needle and knit together with it; the last loop gets
  ``TAIL_LOOPS`` more knits (a tail for the operator), the yarn goes out, then that loop is
  dropped. Loops are first parked so neighbours in the chain sit on opposite beds (one
  transfer pass at racking 0), which makes every chain step a single transfer.
* **Closing bind-off** (a cap, at most ``CAP_CLOSE`` loops): the chain takes front and back
  loops alternately from left to right, which joins the two beds and closes the top.
* **Waste yarn and drop** (``finish="waste"``): ``WASTE_COURSES`` courses of the waste carrier
  in the round hold the last course, the waste yarn goes out, then every needle is dropped.

Conventions of ``planner.schedule.scheduler``: ``needles`` are in yarn order (front left to
right, then back right to left), ``loops`` counts the loops per needle and is kept up to date.
"""

from __future__ import annotations

from planner.knitout.program import Needle
from planner.schedule.builder import Builder
from planner.schedule.needles import park_of
from planner.schedule.transfers import MovePlanner

WASTE_COURSES = 6  # courses of waste yarn that hold the last course before the drop
TAIL_LOOPS = 2  # extra loops after a bind-off chain, so the operator has a tail to secure
CAP_CLOSE = 8  # a top tube of at most this many loops is a cap: its bind-off closes it


def forward(needle: Needle) -> str:
    """Knitting direction of a loop when the yarn goes round the tube in yarn order."""
    return "+" if needle.bed == "f" else "-"


def yarn_directions(needles: list[Needle], away: str | None) -> tuple[list[Needle], list[str]]:
    """Needles in knitting order and the direction of each: round the tube in yarn order, or,
    for a fresh yarn (``away``: the direction its first pass must run) whose first loop would
    be knit toward the hook (a tube on one bed), round the other way."""
    dirs = [forward(n) for n in needles]
    if away is not None and dirs and dirs[0] != away:
        flip = {"+": "-", "-": "+"}
        needles, dirs = needles[::-1], [flip[d] for d in dirs[::-1]]
    return needles, dirs


def zigzag(needles: list[Needle]) -> list[Needle]:
    """Front and back loops alternately, left to right (the closing order of a cap)."""
    front = sorted((n for n in needles if n.bed == "f"), key=lambda n: n.index)
    back = sorted((n for n in needles if n.bed == "b"), key=lambda n: n.index)
    out = []
    for i in range(max(len(front), len(back))):
        out += front[i:i + 1] + back[i:i + 1]
    return out


def alternate_beds(mover: MovePlanner, needles: list[Needle]) -> list[Needle]:
    """Park every loop whose bed matches its predecessor's on its free facing hook."""
    out = [needles[0]]
    moves = []
    for n in needles[1:]:
        if n.bed == out[-1].bed:
            moves.append((n, park_of(n)))
            n = park_of(n)
        out.append(n)
    if moves:
        mover.run_moves(moves, "bind-off")
    return out


def bind_off(b: Builder, mover: MovePlanner, loops: dict[Needle, int], needles: list[Needle],
             carrier: str, *, away: str | None = None) -> None:
    """Chain bind-off of one tube (closing if it is a cap); takes the carrier out. ``away``:
    the yarn is fresh and its first pass must run that way (away from the yarn inserting
    hook), so a cap closes in that direction (mirrored: the same chain)."""
    closing = len(needles) <= CAP_CLOSE
    cap_dir = "+"
    if closing:
        needles = zigzag(needles)
        if away == "-":
            needles, cap_dir = needles[::-1], "-"
    b.comment(f"{'closing ' if closing else ''}bind-off of {len(needles)} loops")
    if closing:
        dirs = [cap_dir] * len(needles)
    else:
        needles, dirs = yarn_directions(needles, away)
        needles = alternate_beds(mover, needles)
    for i, n in enumerate(needles):
        b.knit(dirs[i], n, carrier)
        loops[n] = 1
        if i + 1 < len(needles):
            mover.run_moves([(n, needles[i + 1])], "bind-off", {needles[i + 1]})
    last, d = needles[-1], dirs[-1]
    for k in range(TAIL_LOOPS):
        b.knit(d if k % 2 else ("-" if d == "+" else "+"), last, carrier)
    b.outhook(carrier)
    b.drop(last)
    loops.pop(last, None)


def waste_and_drop(b: Builder, loops: dict[Needle, int], needles: list[Needle],
                   carrier: str) -> None:
    """Waste-yarn courses over the tube (a fresh yarn: its first pass runs away from the
    hook), waste yarn out, then drop every needle."""
    b.comment(f"waste yarn over {len(needles)} loops, then drop")
    needles, dirs = yarn_directions(needles, b.away_from_hook)
    for k in range(WASTE_COURSES):
        for n, d in zip(needles, dirs, strict=True):
            b.knit(d, n, carrier)
            loops[n] = 1
        if k == 0:
            b.release()
    b.outhook(carrier)
    for n in sorted(needles, key=lambda n: (n.bed, n.index)):
        b.drop(n)
        loops.pop(n, None)
