"""The worked two-row example of dat-format.md §2.12, pixel for pixel."""

from __future__ import annotations

import struct

import numpy as np

from drivers.shima import decode_dat, dump_dat, encode_dat
from drivers.shima.container import PIXELS_AT, decode_container
from planner.knitout import knitout_text, parse_knitout

EXAMPLE = """;!knitout-2
;;Machine: SWG091N2
;;Carriers: 1 2 3 4 5 6 7 8 9 10
;;Position: Keep
in 3
knit - f13 3
knit - f12 3
knit - f11 3
knit + f11 3
knit + f12 3
knit + f13 3
out 3
"""

# Row 8 exactly as the doc lists it: colour×run, single pixels otherwise.
ROW_8 = ("0×11 20 0 19 0 18 0 17 0 16 0 15 0 14 0 13 0 12 0 11 0 10 0 9 0 8 0 7 0 6 0 5 10 4 0 3 "
         "0 2 0 7 0×4 13 51×3 13 0×4 7 0 2 0 3 3 4 0 5 0 6 5 7 0 8 0 9 1 10 3 11 0 12 0 13 0 14 "
         "0 15 0 16 0 17 0 18 0 19 0 20 0×11")


def expand(spec: str) -> list[int]:
    out: list[int] = []
    for token in spec.split():
        colour, _, count = token.partition("×")
        out += [int(colour)] * int(count or 1)
    return out


def encoded() -> bytes:
    return encode_dat(parse_knitout(EXAMPLE))


def test_header_size_and_raster():
    data = encoded()
    assert len(data) == 2926
    assert data[:18].hex(" ") == "00 00 00 00 70 00 14 00 e8 03 00 00 00 00 00 00 e8 03"
    assert struct.unpack_from("<4H", data, 0) == (0, 0, 112, 20)  # 113 x 21
    assert decode_container(data).shape == (21, 113)


def test_row_8_pixel_for_pixel():
    img = decode_container(encoded())
    assert img[8].tolist() == expand(ROW_8)


def test_row_9_differs_only_in_direction_and_gripper_out():
    img = decode_container(encoded())
    expected = np.array(expand(ROW_8), dtype=np.uint8)
    expected[49] = expected[63] = 6  # L1 / R1 direction: rightward
    expected[59 + 3 + 2 * 10] = 103  # R10: gripper out of carrier 3
    assert img[9].tolist() == expected.tolist()


def test_fixed_rows_and_width_line():
    img = decode_container(encoded())
    for y, colour, direction in [(5, 216, 6), (6, 51, 7), (7, 52, 6), (10, 51, 7), (11, 52, 6),
                                 (12, 3, 7)]:
        row = img[y]
        assert row[54] == 13 and row[58] == 13, y
        assert row[55:58].tolist() == [colour] * 3, y
        assert row[49] == direction and row[63] == direction, y
        assert row[42] == 10, y  # L4 = 10
        assert row[68] == 255 and row[80] == 1, y  # R3 = 255, R9 = 1
        assert row[62 + 2 * 6] == 0, y  # R6: no stitch number on fixed rows
    assert img[12][44] == 1 and img[12][62 + 2 * 7] == 11  # L3 = 1, R7 = 11
    width_line = img[14]
    assert width_line[48] == 11  # position 11 mod 100
    assert width_line[50:63].tolist() == [1] * 13
    assert np.count_nonzero(width_line) == 14
    assert not img[15].any()  # 11 // 100 = 0


def test_blank_rows_are_one_run():
    data = encoded()
    offset = PIXELS_AT
    for _ in range(5):  # rows 0-4: a single run of 113 zeros each
        assert data[offset:offset + 2] == bytes([0, 0x71])
        offset += 2
    assert data[offset:offset + 8].hex(" ") == "00 0b 14 01 00 01 13 01"  # row 5 starts


def test_row_8_run_bytes_start_as_documented():
    data = encoded()
    runs = data[PIXELS_AT:]
    pairs = [tuple(runs[i:i + 2]) for i in range(0, len(runs), 2)]
    # rows 0-4 one pair each; rows 5, 6, 7 precede row 8: find row 8's first pair by pixel count
    count, index = 0, 0
    while count < 8 * 113:
        count += pairs[index][1]
        index += 1
    assert bytes(sum(pairs[index:index + 4], ())).hex(" ") == "00 0b 14 01 00 01 13 01"


def test_decodes_back_to_the_example():
    decoded = decode_dat(encoded())
    text = knitout_text(decoded)
    assert text.splitlines()[3:] == EXAMPLE.splitlines()[4:]  # operations, in order
    assert [i.line for i in decoded.instructions] == [8, 8, 8, 8, 9, 9, 9, 9]


def test_dump_shows_rows_and_options():
    dump = dump_dat(encoded())
    assert ".dat 113 x 21 pixels, 2926 bytes" in dump
    assert "position code 11" in dump
    row8 = next(line for line in dump.splitlines() if line.startswith("row     8"))
    assert "pass 1" in row8 and "left" in row8 and "0:51×3" in row8
    assert "R3=3 R6=5 R9=1 R10=3" in row8
