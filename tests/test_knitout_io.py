"""Knitout reader/writer: round trip, every opcode shape, errors that name the line."""

from __future__ import annotations

import pytest

from planner.errors import KnitoutError
from planner.knitout import Instruction, Needle, knitout_text, parse_knitout

SAMPLE = """;!knitout-2
;;Machine: SWG091N2
;;Carriers: 1 2 3 4 5 6 7 8 9 10
;;Position: Center
inhook 3
x-stitch-number 5
x-speed-number 2
x-presser-mode auto
stitch 10 20
;course 0 (knit-graph row 4)
tuck - f10 3
knit + f11 3 ;last stitch
releasehook 3
rack 1
xfer f10 b9
rack 0.25
split + f4 bs5 3 4
miss - b2 3
drop b9
amiss f1
pause
x-unknown-ext a b
outhook 3
;end
"""


def test_round_trip_is_exact():
    program = parse_knitout(SAMPLE)
    assert knitout_text(program) == SAMPLE


def test_records_keep_lines_and_fields():
    program = parse_knitout(SAMPLE)
    knit = next(i for i in program.instructions if i.op == "knit")
    assert knit == Instruction("knit", "+", Needle("f", 11), carriers=("3",), line=12,
                               comment="last stitch")
    rack = [i.value for i in program.instructions if i.op == "rack"]
    assert rack == [1.0, 0.25]
    assert program.carriers == tuple(str(c) for c in range(1, 11))
    assert program.comments[5] == ["course 0 (knit-graph row 4)"]


def test_synonyms_normalise():
    xfer = Instruction("xfer", needle=Needle("f", 1), needle2=Needle("b", 1))
    assert xfer.normalised().op == "split" and xfer.normalised().carriers == ()
    assert xfer.is_transfer


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ("knit + x10 3", "bad needle 'x10'"),
        ("knit * f10 3", "direction must be '+' or '-'"),
        ("frobnicate f1", "unknown opcode 'frobnicate'"),
        ("rack", "takes one racking value"),
        ("rack nan", "finite number"),
        ("xfer f1", "takes two needles"),
        ("in", "needs at least one carrier"),
        ("miss + f1", "miss needs at least one carrier"),
        ("x-stitch-number five", "expected an integer"),
        ("x-presser-mode maybe", "expected on, off or auto"),
        ("pause now", "takes no parameters"),
    ],
)
def test_errors_name_the_line(line, words):
    text = f";!knitout-2\n;;Carriers: 1 2 3\n{line}\n"
    with pytest.raises(KnitoutError) as info:
        parse_knitout(text, source="t.k")
    assert info.value.line == 3
    assert str(info.value).startswith("t.k:3:")
    assert words in str(info.value)


def test_missing_magic():
    with pytest.raises(KnitoutError, match="missing magic line"):
        parse_knitout("knit + f1 3\n")
