"""What a ``.dat`` round trip must keep: per-needle and per-carrier operation sequences.

A ``.dat`` does not keep the order of operations on different needles within one pass, nor
knitout's spelling (``knit + f1`` without carriers is ``drop f1``; ``split`` without carriers is
``xfer``), nor redundant state lines. It does keep, for every needle and every carrier, the
sequence of operations with the racking, stitch and speed numbers they were made under; these
functions compute those sequences so two programs can be compared.

Entries: needle operations are ``(op, direction, needles, carriers, racking, stitch, speed)``
with ``op`` normalised (drop, amiss, xfer, knit, tuck, miss, split), ``direction`` ``None`` for
drop/amiss/xfer and ``stitch`` the transfer stitch for xfer; carrier events are ``(op,)`` for
in/inhook/out/outhook/releasehook.
"""

from __future__ import annotations

from collections import defaultdict

from drivers.shima.codes import STITCH_TABLE
from planner.knitout.program import Instruction, Needle, Program
from planner.profile import MachineProfile

Entry = tuple


def _entries(program: Program, profile: MachineProfile | None = None):
    profile = profile or MachineProfile()
    racking, stitch, xfer_stitch, speed = 0.0, profile.stitch_number, 0, profile.speed_number
    for ins in program.instructions:
        op = ins.op
        if op == "rack":
            racking = float(ins.value)
        elif op == "x-stitch-number":
            stitch = int(ins.value)
        elif op == "stitch":
            stitch = STITCH_TABLE[tuple(ins.values)]
        elif op == "x-xfer-stitch-number":
            xfer_stitch = int(ins.value)
        elif op == "x-speed-number":
            speed = int(ins.value)
        elif ins.is_needle_op:
            yield ins, _normal(ins, racking, stitch, xfer_stitch, speed)
        elif op in ("in", "inhook", "out", "outhook", "releasehook"):
            yield ins, (op,)


def _normal(ins: Instruction, racking: float, stitch: int, xfer_stitch: int, speed: int
            ) -> Entry:
    op, cs = ins.op, ins.carriers
    needles: tuple[Needle, ...] = (ins.needle,) if ins.needle2 is None else (ins.needle,
                                                                             ins.needle2)
    if op == "knit" and not cs:
        op = "drop"
    elif op == "tuck" and not cs:
        op = "amiss"
    elif op == "split" and not cs:
        op = "xfer"
    direction = None if op in ("drop", "amiss", "xfer") else ins.direction
    return (op, direction, needles, cs, racking, xfer_stitch if op == "xfer" else stitch, speed)


def needle_sequences(program: Program, profile: MachineProfile | None = None
                     ) -> dict[Needle, list[Entry]]:
    """For every needle touched, the operations touching it, in program order."""
    out: dict[Needle, list[Entry]] = defaultdict(list)
    for _ins, entry in _entries(program, profile):
        if len(entry) > 1:
            for n in entry[2]:
                out[n].append(entry)
    return dict(out)


def carrier_sequences(program: Program, profile: MachineProfile | None = None
                      ) -> dict[str, list[Entry]]:
    """For every carrier, its in/out/hook events and the operations that use it, in order."""
    out: dict[str, list[Entry]] = defaultdict(list)
    for ins, entry in _entries(program, profile):
        for c in ins.carriers:
            out[c].append(entry)
    return dict(out)


def needle_ops(program: Program, profile: MachineProfile | None = None
               ) -> list[tuple[int, tuple[Needle, int], Entry]]:
    """Every needle operation as ``(instruction index, (first needle, its n-th op there),
    entry)``: the key that pairs an operation of a program with the same one in its ``.dat``
    round trip (the ``.dat`` keeps each needle's order)."""
    index = {id(ins): i for i, ins in enumerate(program.instructions)}
    count: dict[Needle, int] = defaultdict(int)
    out = []
    for ins, entry in _entries(program, profile):
        if len(entry) > 1:
            first = entry[2][0]
            out.append((index[id(ins)], (first, count[first]), entry))
            for n in entry[2]:
                count[n] += 1
    return out
