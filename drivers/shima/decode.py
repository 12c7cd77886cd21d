"""``.dat`` rows → passes → knitout operations: the inverse of ``formation`` + ``layout``.

Needle numbers: a ``.dat`` stores slot columns and a position code ``p``, not needle numbers.
The decoder puts the first slot column at needle ``max(p, 1)`` (for ``Position: Keep`` that is
the original first slot; for Center/Left it is where the machine places the design) and writes
``Position: Keep`` (``Right`` when ``p = 0``), so encoding the decoded program gives the same
file again. Back needles are ``slot - floor(R)`` at the row's racking.

Each decoded instruction's ``line`` is the raster row it came from (``y``, 0 = bottom row; pass
``k`` is row ``7 + k``). State changes (``rack``, ``x-stitch-number``, ``x-speed-number``,
``x-xfer-stitch-number``, ``x-presser-mode``, ``pause``) are emitted just before the first row
that needs them; ``in``/``inhook`` before the row whose gripper code brings the carriers in,
``out``/``outhook`` after the row that takes them out; ``releasehook`` at its release row. Rows
the encoder adds itself (kickbacks, empty carriage moves: colour 16 without a carrier event)
give no operation.
"""

from __future__ import annotations

import math

import numpy as np

from drivers.shima import codes
from drivers.shima.errors import DatFormatError
from drivers.shima.layout import FIRST_PASS_ROW, Frame, RowView
from drivers.shima.passes import AMISS, DROP, MOVE, SPLIT, XFER, YARN, Pass
from planner.knitout.program import Instruction, Needle, Program, new_instruction
from planner.profile import MachineProfile

LEFT_OPTIONS = frozenset({2, 3, 4, 5, 6, 7, 12, 13})
RIGHT_OPTIONS = frozenset({3, 5, 6, 9, 10, 11, 13, 15})
YARN_COLOURS = frozenset(codes.SINGLE_OPS) | frozenset(codes.PAIR_OPS)
DROP_COLOURS = frozenset({codes.KNIT_F, codes.KNIT_B, codes.KNIT_FB})
AMISS_COLOURS = frozenset({codes.TUCK_F, codes.TUCK_B, codes.TUCK_FB})
XFER_COLOURS = frozenset({codes.XFER_F, codes.XFER_B})
SPLIT_COLOURS = frozenset({codes.SPLIT_F, codes.SPLIT_B})
PAIR_COLOURS = frozenset(codes.PAIR_OPS)
ALLOWED = {YARN: YARN_COLOURS, DROP: DROP_COLOURS, AMISS: AMISS_COLOURS, XFER: XFER_COLOURS,
           SPLIT: SPLIT_COLOURS, MOVE: frozenset({codes.SOFT_MISS})}
CHOICES = {  # option -> allowed values (besides 0)
    ("L", 3): {1}, ("L", 4): {codes.RACK_LEFT, codes.RACK_RIGHT}, ("L", 7): {codes.PAUSE},
    ("L", 12): {codes.SPLIT_ROW, codes.AMISS_ROW}, ("L", 13): {codes.TO_SLIDERS,
                                                                codes.FROM_SLIDERS},
    ("R", 5): {codes.KNIT_CANCEL, codes.CARRIAGE_MOVE}, ("R", 9): {codes.IGNORE_LINKS},
    ("R", 11): {codes.PRESSER_ON}, ("R", 13): {codes.XFER_STITCH_APPLIES},
    ("R", 15): {codes.HOOK_IN, codes.HOOK_OUT, codes.HOOK_RELEASE},
}


def rows_to_passes(frame: Frame, profile: MachineProfile | None = None) -> list[Pass]:
    """The pass rows of ``frame`` as ``Pass`` records (slots = columns from 0); ``line`` is the
    row number. Checks every option value and colour."""
    profile = profile or MachineProfile()
    rows = frame.rows[3:3 + frame.passes]
    return [_row_pass(row, profile) for row in rows]


def _row_pass(row: RowView, profile: MachineProfile) -> Pass:
    y = row.y

    def bad(message: str) -> DatFormatError:
        return DatFormatError(message, row=y)

    for side, options, known in (("L", row.left, LEFT_OPTIONS), ("R", row.right, RIGHT_OPTIONS)):
        for o, v in options.items():
            if o not in known:
                raise bad(f"option {side}{o} = {v} is not one this codec knows; refusing to "
                          "drop it")
            allowed = CHOICES.get((side, o))
            if allowed is not None and v not in allowed:
                raise bad(f"option {side}{o} = {v} is out of range (allowed: "
                          f"{', '.join(str(a) for a in sorted(allowed))})")
    left, right = row.left, row.right
    pitches = left.get(2, 0)
    if pitches > 8 or 4 not in left:
        raise bad(f"racking L2 = {pitches}, L4 = {left.get(4, 0)}: L2 must be 0..8 and L4 10 "
                  "(left) or 11 (right)")
    racking = codes.racking_from_code(pitches, left.get(3, 0), left[4])
    if codes.racking_code(racking) != (pitches, left.get(3, 0), left[4]):
        raise bad(f"racking L2 = {pitches}, L3 = {left.get(3, 0)}, L4 = {left[4]} is not a "
                  "canonical code (L4 = 11 means racking >= 1)")
    speed = codes.speed_from_code(left.get(5, 0))
    if speed is None or left.get(5, 0) != left.get(6, 0):
        raise bad(f"speed L5 = {left.get(5, 0)} / L6 = {left.get(6, 0)}: both must be the same "
                  "code, 0 or 11..25 (x-speed-number 1..15)")
    lo, hi = profile.speed_range
    if speed and not lo <= speed <= hi:
        raise bad(f"speed number {speed} (L5 = {left[5]}) is outside {lo}..{hi}")
    if row.columns.size == 0:
        raise bad("pass row with no needle pixels")
    colours = set(int(c) for c in np.unique(row.colours))
    r3 = right.get(3, 0)
    if colours <= XFER_COLOURS:
        kind = XFER
    elif colours <= SPLIT_COLOURS:
        kind = SPLIT
    elif colours == {codes.SOFT_MISS}:
        kind = MOVE
    elif left.get(12) == codes.AMISS_ROW:
        kind = AMISS
    elif r3 == codes.NO_CARRIER:
        kind = DROP
    else:
        kind = YARN
    if not colours <= ALLOWED[kind]:
        extra = sorted(colours - ALLOWED[kind])
        raise bad(f"colour {extra[0]} cannot stand in a {kind} row (colours "
                  f"{sorted(colours)})")
    if colours & set(codes.PAIR_OPS) and left.get(3) != 1:
        raise bad("pair colours (one slot holding a front and a back stitch) need quarter-pitch"
                  " racking (L3 = 1)")
    if kind == MOVE and row.columns.size != 1:
        raise bad("a colour-16 (soft miss) row holds exactly one slot")
    first, last = int(row.columns[0]), int(row.columns[-1])
    if list(row.stop_marks) != [first - 1, last + 1]:
        raise bad(f"stopping marks (colour 13) at columns {list(row.stop_marks)}, expected just "
                  f"outside the row's slots: {first - 1} and {last + 1}")
    direction = codes.CODE_DIRECTION[row.direction]
    if (direction is None) != (kind == XFER):
        raise bad("transfer rows have no direction (marker 1); every other row goes left (7) "
                  "or right (6)")
    expected_r5 = codes.KNIT_CANCEL if kind == XFER else None
    r5 = right.get(5, 0)
    if (expected_r5 is not None and r5 != expected_r5) or (expected_r5 is None and
                                                           r5 == codes.KNIT_CANCEL):
        raise bad(f"R5 = {r5}: transfer rows have knit cancel (1), other rows 0 or 2")
    if right.get(9) != codes.IGNORE_LINKS:
        raise bad("R9 (ignore links process) must be 1 on every pass row")
    expected_r12 = {SPLIT: codes.SPLIT_ROW, AMISS: codes.AMISS_ROW}.get(kind, 0)
    if left.get(12, 0) != expected_r12:
        raise bad(f"L12 = {left.get(12, 0)} but the row is a {kind} row (split 10, a-miss 20)")
    if kind != XFER and left.get(13, 0):
        raise bad("L13 (slider transfer) on a row without transfers")
    stitch = right.get(6, 0)
    if kind == XFER:
        if r3 != 0:
            raise bad(f"R3 = {r3} on a transfer row (transfers carry no yarn: 0)")
        if bool(stitch) != (right.get(13, 0) == codes.XFER_STITCH_APPLIES):
            raise bad(f"transfer stitch R6 = {stitch} needs R13 = 100 (and R13 = 100 a "
                      "non-zero R6)")
    else:
        lo, hi = profile.stitch_range
        if not lo <= stitch <= hi:
            raise bad(f"stitch number R6 = {stitch} is outside {lo}..{hi}")
        if right.get(13, 0):
            raise bad("R13 (transfer stitch) on a row without transfers")
    carriers: tuple[str, ...] = ()
    if kind in (YARN, SPLIT) or (kind == MOVE and r3 != codes.NO_CARRIER):
        found = codes.carriers_from_code(r3)
        if found is None:
            raise bad(f"R3 = {r3} is no carrier code (1..10, or two carriers such as 34, 30, "
                      "110, 103)")
        carriers = found
    elif kind == AMISS and r3 != 0:
        raise bad(f"R3 = {r3} on an a-miss row (must be 0)")
    elif kind in (DROP,) and r3 != codes.NO_CARRIER:
        raise bad(f"R3 = {r3} on a drop row (must be 255)")
    gripper, hook = right.get(10, 0), right.get(15, 0)
    if gripper:
        code = r3 if carriers else -1
        if gripper not in (code, code + codes.GRIPPER_OUT):
            raise bad(f"gripper R10 = {gripper} must be the row's carrier code {r3} (in) or "
                      f"{r3 + codes.GRIPPER_OUT} (out)")
    if hook and (not carriers
                 or (hook == codes.HOOK_IN and gripper != r3)
                 or (hook == codes.HOOK_OUT and gripper != r3 + codes.GRIPPER_OUT)
                 or (hook == codes.HOOK_RELEASE and (kind != MOVE or gripper))):
        raise bad(f"hook R15 = {hook} does not fit the row (hook-in goes with a gripper-in, "
                  "hook-out with a gripper-out, release on its own colour-16 row)")
    presser = right.get(11, 0) == codes.PRESSER_ON
    if presser and kind not in (YARN, SPLIT):
        raise bad("presser R11 on a row that forms no loops with yarn")
    return Pass(kind, direction, racking, carriers, stitch, speed,
                row.columns.tolist(), row.colours.tolist(), presser=presser, gripper=gripper,
                hook=hook, slider=left.get(13, 0), carriage_move=r5 == codes.CARRIAGE_MOVE,
                pause=left.get(7) == codes.PAUSE, line=y)


def front_bed(p: Pass) -> str:
    """Bed a front-side transfer leaves from (the slider when L13 says from sliders)."""
    return "fs" if p.slider == codes.FROM_SLIDERS else "f"


def back_bed(p: Pass) -> str:
    return "bs" if p.slider == codes.FROM_SLIDERS else "b"


def to_front(p: Pass) -> str:
    """Bed a back-to-front transfer lands on (the slider when L13 says to sliders)."""
    return "fs" if p.slider == codes.TO_SLIDERS else "f"


def to_back(p: Pass) -> str:
    return "bs" if p.slider == codes.TO_SLIDERS else "b"


def _undirected_order(p: Pass, prev: Pass | None) -> list[tuple[int, int, bool]]:
    """(column, colour, back) of a drop, a-miss or transfer row in an order the encoder turns
    into this same row again: left to right, except that an operation that could not have
    joined the previous row of the same kind goes first (the encoder joins such rows to the
    previous one while slots are free)."""
    order: list[tuple[int, int, bool]] = []
    for col, colour in sorted(zip(p.slots, p.colours, strict=True)):
        if colour in (codes.KNIT_FB, codes.TUCK_FB):
            order += [(col, colour, False), (col, colour, True)]
        else:
            order.append((col, colour, colour in (codes.KNIT_B, codes.TUCK_B)))
    if prev is None or prev.kind != p.kind:
        return order
    held = dict(zip(prev.slots, prev.colours, strict=True))
    quarter = p.racking != math.floor(p.racking)
    for k, (col, _colour, back) in enumerate(order):
        if col not in held:
            continue
        old = held[col]
        old_back = old in (codes.KNIT_B, codes.TUCK_B)
        if not quarter or old in (codes.KNIT_FB, codes.TUCK_FB) or old_back == back:
            return [order[k]] + order[:k] + order[k + 1:]
    return order


def passes_to_program(passes: list[Pass], position: int,
                      profile: MachineProfile | None = None, *, pause_at_end: bool = False
                      ) -> Program:
    """Knitout operations of decoded ``passes`` (see the module docstring for the needles)."""
    profile = profile or MachineProfile()
    base = max(position, 1)
    program = Program(headers={"Carriers": " ".join(codes.CARRIER_NAMES),
                               "Position": "Keep" if position >= 1 else "Right"})
    out = program.instructions
    emit = out.append
    make = new_instruction
    cache: dict[str, dict[int, Needle]] = {bed: {} for bed in ("f", "b", "fs", "bs")}

    def needle(bed: str, index: int) -> Needle:
        n = cache[bed].get(index)
        if n is None:
            n = cache[bed][index] = Needle(bed, index)
        return n

    width = max((max(p.slots) for p in passes), default=0) + 1
    by_column: dict[tuple[str, int], list[Needle]] = {}

    def columns(bed: str, shift: int) -> list[Needle]:
        """The needles of bed ``bed`` in columns 0..width-1 at racking shift ``shift``."""
        found = by_column.get((bed, shift))
        if found is None:
            found = by_column[(bed, shift)] = [needle(bed, base + c - shift)
                                               for c in range(width)]
        return found

    racking, stitch, xfer_stitch = 0.0, profile.stitch_number, 0
    speed, presser = profile.speed_number, False
    for i, p in enumerate(passes):
        prev = passes[i - 1] if i else None
        y = p.line
        if p.pause:
            emit(Instruction("pause", line=y))
        if p.racking != racking:
            racking = p.racking
            emit(Instruction("rack", value=racking, line=y))
        if p.speed != speed:
            speed = p.speed
            emit(Instruction("x-speed-number", value=speed, line=y))
        if p.kind == XFER:
            if p.stitch != xfer_stitch:
                xfer_stitch = p.stitch
                emit(Instruction("x-xfer-stitch-number", value=xfer_stitch, line=y))
        elif p.stitch != stitch:
            stitch = p.stitch
            emit(Instruction("x-stitch-number", value=stitch, line=y))
        if p.kind in (YARN, SPLIT) and p.presser != presser:
            presser = p.presser
            emit(Instruction("x-presser-mode", value="on" if presser else "off", line=y))
        cs = p.carriers
        code = codes.carrier_code(cs) if cs else 0
        if cs and p.gripper == code:
            emit(Instruction("inhook" if p.hook == codes.HOOK_IN else "in", carriers=cs, line=y))
        shift = math.floor(p.racking)
        d = p.direction
        if p.kind in (DROP, AMISS, XFER):
            for col, colour, back in _undirected_order(p, prev):
                front_n = base + col
                back_n = front_n - shift
                if p.kind == XFER:
                    if colour == codes.XFER_F:
                        src, dst = needle(front_bed(p), front_n), needle(to_back(p), back_n)
                    else:
                        src, dst = needle(back_bed(p), back_n), needle(to_front(p), front_n)
                    emit(make("xfer", None, src, dst, (), None, (), y, ""))
                else:
                    n = needle("b", back_n) if back else needle("f", front_n)
                    emit(make("drop" if p.kind == DROP else "amiss", None, n, None, (), None,
                              (), y, ""))
        elif p.kind in (YARN, SPLIT):
            cols, colours = p.slots, p.colours
            if d == "-":
                cols, colours = cols[::-1], colours[::-1]
            if p.kind == YARN and PAIR_COLOURS.isdisjoint(colours):  # the common case, lean
                front_at = columns("f", 0)
                back_at = columns("b", shift)
                single_ops = codes.SINGLE_OPS
                for col, colour in zip(cols, colours, strict=True):
                    op, back = single_ops[colour]
                    emit(make(op, d, back_at[col] if back else front_at[col], None, cs, None,
                              (), y, ""))
            else:
                for col, colour in zip(cols, colours, strict=True):
                    front_n = base + col
                    single = codes.SINGLE_OPS.get(colour)
                    back_n = front_n - shift
                    if p.kind == SPLIT:
                        f, b = needle("f", front_n), needle("b", back_n)
                        src, dst = (f, b) if colour == codes.SPLIT_F else (b, f)
                        emit(make("split", d, src, dst, cs, None, (), y, ""))
                        continue
                    if single is not None:
                        ops = [single]
                    else:
                        f_op, b_op = codes.PAIR_OPS[colour]
                        ops = [(f_op, False), (b_op, True)] if d == "+" else [(b_op, True),
                                                                              (f_op, False)]
                    for op, back in ops:
                        n = needle("b", back_n) if back else needle("f", front_n)
                        emit(make(op, d, n, None, cs, None, (), y, ""))
        if cs and p.gripper == code + codes.GRIPPER_OUT:
            emit(Instruction("outhook" if p.hook == codes.HOOK_OUT else "out", carriers=cs,
                             line=y))
        if p.hook == codes.HOOK_RELEASE:
            emit(Instruction("releasehook", carriers=cs, line=y))
    if pause_at_end:
        emit(Instruction("pause", line=FIRST_PASS_ROW + len(passes)))
    return program
