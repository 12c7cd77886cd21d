"""Unreadable .dat files: a clear DatFormatError with the byte offset or row, never a crash."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from drivers.shima import DatFormatError, decode_dat, dump_dat, encode_dat
from drivers.shima.container import PIXELS_AT, decode_container, encode_container
from planner.errors import InputError
from planner.knitout import parse_knitout

EXAMPLE = (";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\nin 3\n"
           "knit - f13 3\nknit - f12 3\nknit - f11 3\nknit + f11 3\nknit + f12 3\nknit + f13 3\n"
           "out 3\n")


@pytest.fixture()
def good() -> bytes:
    return encode_dat(parse_knitout(EXAMPLE))


def raster(data: bytes) -> np.ndarray:
    return decode_container(data).copy()


def decode_error(data: bytes) -> DatFormatError:
    with pytest.raises(DatFormatError) as info:
        decode_dat(data)
    assert isinstance(info.value, InputError)
    return info.value


def test_truncated_header(good):
    err = decode_error(good[:300])
    assert err.offset == 300 and "truncated" in str(err)


def test_truncated_in_the_pixels(good):
    err = decode_error(good[:-40])  # the last 20 runs: rows 12-20 lose their pixels
    assert "truncated" in str(err) and err.row == 12 and err.offset == len(good) - 40


def test_odd_byte_count(good):
    err = decode_error(good[:-1])
    assert err.offset == len(good) - 2 and "cut off" in str(err)


@pytest.mark.parametrize("offset", [8, 16])
def test_bad_magic(good, offset):
    data = bytearray(good)
    struct.pack_into("<H", data, offset, 999)
    err = decode_error(bytes(data))
    assert err.offset == offset and "magic is 999" in str(err)


def test_bad_origin(good):
    data = bytearray(good)
    struct.pack_into("<H", data, 2, 1)
    assert decode_error(bytes(data)).offset == 2


def test_run_crossing_a_row_end(good):
    # rows 0-4 are one run of 113 each; make the first run 120 and the second 106
    data = bytearray(good)
    data[PIXELS_AT + 1] = 120
    data[PIXELS_AT + 3] = 106
    err = decode_error(bytes(data))
    assert err.offset == PIXELS_AT and err.row == 0 and "crosses the end of row 0" in str(err)


def test_sizes_that_do_not_multiply_out(good):
    more = bytearray(good)
    struct.pack_into("<H", more, 6, 19)  # header says 20 rows, data holds 21
    err = decode_error(bytes(more))
    assert "do not multiply out" in str(err) and err.offset is not None
    fewer = bytearray(good)
    struct.pack_into("<H", fewer, 4, 113)  # 114 wide: the pixels run out
    err = decode_error(bytes(fewer))
    assert "ends after 2373 of 114x21 = 2394 pixels" in str(err)


def tamper(good: bytes, y: int, x: int, value: int) -> bytes:
    img = raster(good)
    img[y, x] = value
    return encode_container(img)


# (row, x, value, words): the example has n = 3 needle columns; pass rows are 8 and 9
OPTION_CASES = {
    "carrier code": (8, 68, 99, "R3 = 99 is no carrier code"),
    "speed": (8, 40, 30, "speed L5 = 30"),
    "speeds differ": (8, 38, 12, "both must be the same code"),
    "racking side": (8, 42, 12, "option L4 = 12 is out of range"),
    "racking pitches": (8, 46, 9, "L2 must be 0..8"),
    "stitch zero": (8, 74, 0, "stitch number R6 = 0 is outside 1..120"),
    "stitch high": (8, 74, 200, "outside 1..120"),
    "unknown option": (8, 62 + 16, 5, "option R8 = 5 is not one this codec knows"),
    "gripper code": (8, 82, 7, "gripper R10 = 7 must be the row's carrier code 3"),
    "hook value": (8, 62 + 30, 11, "option R15 = 11 is out of range"),
    "presser": (8, 84, 100, "option R11 = 100 is out of range"),
    "direction": (8, 49, 3, "direction markers"),
    "marker": (8, 41, 9, "option marker L5 at x=41 is 9"),
    "colour": (8, 56, 77, "colour 77 cannot stand in a yarn row"),
    "stop mark": (8, 54, 0, "stopping marks"),
    "margin": (8, 5, 3, "lies in a margin"),
    "fixed row": (6, 56, 52, "fixed start row differs"),
    "finishing row": (12, 56, 51, "fixed finishing row differs"),
    "blank row": (2, 30, 1, "expected a blank row"),
    "width line": (14, 55, 0, "width line"),
    "pair without quarter": (8, 56, 3, "need quarter-pitch"),
}


@pytest.mark.parametrize("case", list(OPTION_CASES))
def test_bad_row_contents_name_the_row(good, case):
    y, x, value, words = OPTION_CASES[case]
    err = decode_error(tamper(good, y, x, value))
    assert err.row == y, str(err)
    assert words in str(err), str(err)
    assert str(err).startswith(f".dat, row {y}:")


def test_too_small_for_the_layout():
    img = np.zeros((10, 50), dtype=np.uint8)
    err = decode_error(encode_container(img))
    assert "110 option/margin columns" in str(err)
    assert "raw rows" in dump_dat(encode_container(img))  # the dump still shows it


def test_dump_shows_a_file_the_decoder_refuses(good):
    data = tamper(good, 8, 68, 99)
    assert "R3=99" in dump_dat(data)


def test_random_bytes_never_crash():
    rng = np.random.default_rng(5)
    for size in (0, 10, 1600, 2926, 5000):
        data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        with pytest.raises(DatFormatError):
            decode_dat(data)


def test_random_byte_flips_never_crash(good):
    """Every single-byte change of the example decodes or fails with a DatFormatError."""
    rng = np.random.default_rng(11)
    outcomes = {"decoded": 0, "refused": 0}
    for _ in range(300):
        data = bytearray(good)
        i = int(rng.integers(0, len(data)))
        data[i] = int(rng.integers(0, 256))
        try:
            decode_dat(bytes(data))
            outcomes["decoded"] += 1  # e.g. a palette byte: colours do not matter
        except DatFormatError:
            outcomes["refused"] += 1
    assert outcomes["decoded"] > 0 and outcomes["refused"] > 0
