"""Knitout reader details: header lines, leniency warnings, the fast path's records."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from planner.errors import KnitoutError
from planner.knitout import Instruction, Needle, knitout_text, parse_knitout, read_knitout
from planner.knitout.program import new_instruction


def test_header_lines_and_late_header_is_a_comment():
    text = ";!knitout-2\n;;Machine: SWG091N2\n;;Carriers: 1 2 3\nin 3\n;;Width: 20\n"
    program = parse_knitout(text)
    assert program.header_lines == {"Machine": 2, "Carriers": 3}
    assert "Width" not in program.headers
    assert program.comments[1] == [";Width: 20"]
    assert knitout_text(program) == text


def test_warnings_for_what_is_accepted_leniently():
    text = (";!knitout-3\r\n;;Carriers: 1 2\r\n;;Carriers: 1 2 3\r\n;;Colour: red\r\n"
            "knit + f1 1\r\n")
    program = parse_knitout(text)
    assert program.headers["Carriers"] == "1 2 3"
    assert program.warnings == [
        "line 1: knitout version 3 is newer than 2; read as version 2",
        "line 3: header Carriers repeated (line 2); the later value is used",
        "line 4: unknown header 'Colour' kept",
        "line 5: CRLF line ends (knitout uses LF); accepted",
    ]
    assert program.instructions[0].line == 5 and program.instructions[0].comment == ""


def test_warnings_do_not_take_part_in_equality():
    a = parse_knitout(";!knitout-2\n;;Carriers: 1\nknit + f1 1\n")
    b = parse_knitout(";!knitout-2\r\n;;Carriers: 1\r\nknit + f1 1\r\n")
    assert a.warnings == [] and b.warnings
    assert a == b


def test_source_comments_survive():
    text = ";!knitout-2\n;;Carriers: 1\n;!source: sleeve.obj:12\nknit + f1 1 ;!source: row 3\n"
    program = parse_knitout(text)
    assert program.comments[0] == ["!source: sleeve.obj:12"]
    assert program.instructions[0].comment == "!source: row 3"
    assert knitout_text(program) == text


@pytest.mark.parametrize("line", ["knit + f1 3", "tuck - b-2 3 4", "miss + fs7 1", "knit - f5",
                                  "knit + f3 1 ;note"])
def test_fast_path_matches_the_general_records(line):
    ins = parse_knitout(f";!knitout-2\n{line}\n").instructions[0]
    words = line.split(";")[0].split()
    expected = Instruction(words[0], words[1], Needle.parse(words[2]), carriers=tuple(words[3:]),
                           line=2, comment=line.partition(";")[2])
    assert ins == expected and hash(ins) == hash(expected)
    assert type(ins) is Instruction


def test_new_instruction_is_a_frozen_instruction():
    ins = new_instruction("xfer", None, Needle("f", 1), Needle("b", 1), (), None, (), 7, "")
    assert ins == Instruction("xfer", needle=Needle("f", 1), needle2=Needle("b", 1), line=7)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ins.line = 8  # type: ignore[misc]
    assert dataclasses.replace(ins, line=8).line == 8
    assert pickle.loads(pickle.dumps(ins)) == ins


@pytest.mark.parametrize(("line", "words"), [
    ("knit + q1 3", "bad needle 'q1'"),
    ("knit ~ f1 3", "direction must be '+' or '-'"),
    ("tuck + f1x 3", "bad needle 'f1x'"),
    ("miss - f1", "miss needs at least one carrier"),
    ("drop f1 3", "takes one needle"),
    ("xfer f1 b1 3", "takes two needles"),
])
def test_fast_path_errors_name_the_line(line, words):
    with pytest.raises(KnitoutError) as info:
        parse_knitout(f";!knitout-2\n;;Carriers: 3\n\n{line}\n", source="p.k")
    assert info.value.line == 4 and words in str(info.value)


def test_every_opcode_of_the_spec_reads():
    ops = ["in 1", "inhook 1", "releasehook 1", "out 1", "outhook 1", "stitch 5 15", "rack -0.75",
           "knit + f1 1", "tuck - b2 1", "split + f1 b1 1", "miss - f3 1", "drop b4", "amiss f5",
           "xfer f6 bs6", "pause", "x-stitch-number 40", "x-speed-number 3",
           "x-presser-mode auto", "x-xfer-stitch-number 0", "x-sub-roller-number 2"]
    program = parse_knitout(";!knitout-2\n;;Carriers: 1\n" + "\n".join(ops) + "\n")
    assert [i.op for i in program.instructions] == [o.split()[0] for o in ops]
    assert knitout_text(program).splitlines()[2:] == ops


def test_read_knitout_streams_files_and_names_bad_bytes(tmp_path):
    good = tmp_path / "p.k"
    good.write_bytes(b";!knitout-2\r\n;;Carriers: 1\r\nknit + f1 1 ;a\rb\r\n")
    program = read_knitout(good)
    assert program.instructions[0].comment == "a\rb"  # only LF ends a line
    assert program.warnings == ["line 3: CRLF line ends (knitout uses LF); accepted"]
    bad = tmp_path / "bad.k"
    bad.write_bytes(b";!knitout-2\nknit + f1 1 ;caf\xe9\n")
    with pytest.raises(KnitoutError, match=r"bad.k: not UTF-8 text \(byte 28\)"):
        read_knitout(bad)
    with pytest.raises(KnitoutError, match="cannot read knitout file"):
        read_knitout(tmp_path / "missing.k")


def test_repeated_lines_keep_their_own_line_and_comment():
    program = parse_knitout(";!knitout-2\nknit + f1 3\nknit + f1 3 ;second\nknit + f1 3\n")
    assert [(i.line, i.comment) for i in program.instructions] == [(2, ""), (3, "second"),
                                                                   (4, "")]
    assert len({i for i in program.instructions}) == 3  # equal fields but for line/comment
    assert program.instructions[0].needle is program.instructions[2].needle
