"""decode(encode(k)) keeps every needle's and carrier's operation sequence; encode(decode(d)) is
byte-identical; decoded programs still knit on the virtual bed."""

from __future__ import annotations

import pytest

from drivers.shima import decode_dat, encode_dat, read_passes
from drivers.shima.compare import carrier_sequences, needle_sequences
from drivers.shima.passes import MOVE, SPLIT, XFER, YARN
from planner.knitout import parse_knitout
from planner.knitout.bed import VirtualBed
from planner.knitout.program import Needle
from planner.profile import MachineProfile

HEAD = ";!knitout-2\n;;Machine: SWG091N2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\n"


def course(direction: str, bed: str, lo: int, hi: int, cs: str, op: str = "knit") -> list[str]:
    needles = range(lo, hi + 1) if direction == "+" else range(hi, lo - 1, -1)
    return [f"{op} {direction} {bed}{n} {cs}" for n in needles]


def drops(lo: int, hi: int, beds: str = "fb") -> list[str]:
    return [f"drop {b}{n}" for b in beds for n in range(lo, hi + 1)]


def flat_jersey() -> str:
    lines = ["x-stitch-number 40", "x-speed-number 3", "inhook 3"]
    lines += course("-", "f", 1, 12, "3")
    lines += ["releasehook 3"]
    for row in range(6):
        lines += course("+" if row % 2 == 0 else "-", "f", 1, 12, "3")
        if row == 2:
            lines += ["x-stitch-number 45", "x-speed-number 0"]
    lines += ["outhook 3"] + drops(1, 12, "f")
    return HEAD + "\n".join(lines) + "\n"


def tube_in_the_round(courses: int = 5) -> str:
    lines = ["x-presser-mode auto", "in 5"]
    for _ in range(courses):
        lines += course("+", "f", 1, 10, "5") + course("-", "b", 1, 10, "5")
    lines += ["out 5"] + drops(1, 10)
    return HEAD + "\n".join(lines) + "\n"


def tube_with_decrease() -> str:
    lines = ["in 4"]
    lines += course("+", "f", 1, 10, "4") + course("-", "b", 1, 10, "4")
    lines += ["xfer f10 b10"]  # right edge: front loop onto the back edge needle
    lines += course("+", "f", 1, 9, "4") + course("-", "b", 1, 10, "4")
    lines += ["rack -1", "xfer b10 f9", "rack 0"]  # back edge loop onto the front, racked
    lines += course("+", "f", 1, 9, "4") + course("-", "b", 1, 9, "4")
    lines += ["xfer f1 b1"] + course("+", "f", 2, 9, "4") + course("-", "b", 1, 9, "4")
    lines += ["rack 1", "xfer b1 f2", "rack 0"]  # left edge, racked the other way
    lines += course("+", "f", 2, 9, "4") + course("-", "b", 2, 9, "4")
    lines += ["out 4"] + drops(2, 9)
    return HEAD + "\n".join(lines) + "\n"


def all_needle_quarter_rack() -> str:
    lines = ["in 6", "rack 0.25"]
    for row in range(4):
        if row % 2 == 0:  # rightward: front then back in each slot
            for n in range(1, 9):
                lines += [f"knit + f{n} 6", f"{'tuck' if row == 2 else 'knit'} + b{n} 6"]
        else:  # leftward: back then front
            for n in range(8, 0, -1):
                lines += [f"knit - b{n} 6", f"knit - f{n} 6"]
    lines += ["out 6"]
    lines += [x for n in range(1, 9) for x in (f"drop f{n}", f"drop b{n}")]  # paired drops
    lines += ["rack 0"]
    return HEAD + "\n".join(lines) + "\n"


def sliders_and_split() -> str:
    lines = ["in 2 7"]
    lines += course("+", "f", 1, 8, "2 7") + course("-", "b", 1, 8, "2 7")
    lines += ["xfer f3 bs3", "xfer f4 bs4", "xfer b6 fs6"]  # to sliders
    lines += course("+", "f", 5, 8, "2 7")
    lines += ["xfer bs3 f3", "xfer bs4 f4", "xfer fs6 b6"]  # back from sliders
    lines += ["split + f2 b2 2 7", "split + f5 b5 2 7", "split - b7 f7 2 7"]
    lines += ["split + f1 b1"]  # no carriers: a transfer
    lines += course("-", "b", 1, 8, "2 7")
    lines += ["miss + f9 2 7", "tuck - f8 2 7", "amiss f4", "pause"]
    lines += course("+", "f", 1, 8, "2 7")
    lines += ["out 2 7"] + drops(1, 9)
    return HEAD + "\n".join(lines) + "\n"


CASES = {
    "flat jersey": flat_jersey,
    "tube in the round": tube_in_the_round,
    "tube with decrease": tube_with_decrease,
    "all-needle quarter rack": all_needle_quarter_rack,
    "sliders and split": sliders_and_split,
}


@pytest.fixture(params=list(CASES), ids=list(CASES))
def knitout(request) -> str:
    return CASES[request.param]()


def test_cases_are_valid_knitting(knitout):
    """Each case is a program the machine could knit (the virtual bed's rules)."""
    VirtualBed(MachineProfile()).run(parse_knitout(knitout))


def test_decode_keeps_needle_and_carrier_sequences(knitout):
    program = parse_knitout(knitout)
    decoded = decode_dat(encode_dat(program))
    assert needle_sequences(decoded) == needle_sequences(program)
    assert carrier_sequences(decoded) == carrier_sequences(program)


def test_reencode_is_byte_identical(knitout):
    data = encode_dat(parse_knitout(knitout))
    assert encode_dat(decode_dat(data)) == data


def test_decoded_program_knits_on_the_virtual_bed(knitout):
    VirtualBed(MachineProfile()).run(decode_dat(encode_dat(parse_knitout(knitout))))


def test_decoded_lines_are_dat_rows(knitout):
    data = encode_dat(parse_knitout(knitout))
    frame, passes = read_passes(data)
    rows = {p.line for p in passes}
    decoded = decode_dat(data)
    assert {ins.line for ins in decoded.instructions} <= rows | {8 + len(passes)}
    assert min(rows) == 8 and max(rows) == 7 + frame.passes


def _shifted(sequences: dict, by: int) -> dict:
    def move(n: Needle) -> Needle:
        return Needle(n.bed, n.index + by)

    return {move(n): [e[:2] + (tuple(move(m) for m in e[2]),) + e[3:] for e in seq]
            for n, seq in sequences.items()}


def test_center_position_places_the_design_mid_bed():
    program = parse_knitout(tube_in_the_round().replace("Position: Keep", "Position: Center"))
    data = encode_dat(program)
    decoded = decode_dat(data)
    # 10 needles on the 540-needle bed: position round((540 - 10) / 2) = 265 for needle 1
    assert decoded.headers["Position"] == "Keep"
    assert needle_sequences(decoded) == _shifted(needle_sequences(program), 264)
    assert encode_dat(decoded) == data


def test_passes_are_formed_as_the_machine_runs_them():
    frame, passes = read_passes(encode_dat(parse_knitout(tube_with_decrease())))
    kinds = [p.kind for p in passes]
    # course 1 front, back; xfer row; course 2; two xfer rows at racks -1 and 1 ...
    assert kinds[:3] == [YARN, YARN, XFER]
    xfers = [p for p in passes if p.kind == XFER]
    assert [p.racking for p in xfers] == [0, -1, 0, 1]
    assert all(p.direction is None for p in xfers)
    assert [p.direction for p in passes if p.kind == YARN][:2] == ["+", "-"]
    quarter = read_passes(encode_dat(parse_knitout(all_needle_quarter_rack())))[1]
    yarn = [p for p in quarter if p.kind == YARN]
    assert len(yarn) == 4 and all(len(p.slots) == 8 for p in yarn)  # f+b share each slot
    assert set(yarn[0].colours) == {3} and set(yarn[2].colours) == {41}
    split = read_passes(encode_dat(parse_knitout(sliders_and_split())))[1]
    assert [p.kind for p in split].count(SPLIT) == 2  # split + (f2, f5) and split - (b7)
    assert [p.slider for p in split if p.kind == XFER] == [1, 3, 0]


def test_kickback_when_the_carrier_is_on_the_wrong_side():
    text = HEAD + "\n".join(["in 3"] + course("+", "f", 1, 6, "3") + course("+", "f", 1, 6, "3")
                            + course("-", "f", 1, 6, "3") + ["out 3"] + drops(1, 6, "f")) + "\n"
    program = parse_knitout(text)
    data = encode_dat(program)
    _, passes = read_passes(data)
    # second rightward course: carrier 3 waits right of f6, so a leftward kickback brings it
    # back left of f1 first; the leftward course then needs none; out is a rightward move
    assert [(p.kind, p.direction) for p in passes] == [
        (YARN, "+"), (MOVE, "-"), (YARN, "+"), (YARN, "-"), (MOVE, "+"), ("drop", "-")]
    kick = passes[1]
    assert kick.carriers == ("3",) and kick.slots == [0] and kick.colours == [16]  # column 0
    # the fixed rows leave the carriage on the right: the first rightward pass is a carriage
    # move (R5 = 2); the kickback took it left, so the second rightward pass is not
    assert [p.carriage_move for p in passes] == [True, False, False, False, False, False]
    assert needle_sequences(decode_dat(data)) == needle_sequences(program)


@pytest.mark.parametrize(("position", "code", "first"), [("Left", 1, 1), ("Right", 0, 1),
                                                         ("Keep", 1, 1)])
def test_left_right_keep_position_codes(position, code, first):
    program = parse_knitout(flat_jersey().replace("Position: Keep", f"Position: {position}"))
    data = encode_dat(program)
    frame, _ = read_passes(data)
    assert frame.position == code
    decoded = decode_dat(data)
    assert min(n.index for n in needle_sequences(decoded)) == first
    assert decoded.headers["Position"] == ("Right" if code == 0 else "Keep")
    assert encode_dat(decoded) == data
