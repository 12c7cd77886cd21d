"""What the reference converter mis-encodes silently is an error here, naming the knitout line."""

from __future__ import annotations

import pytest

from drivers.shima import DatEncodeError, encode_dat
from planner.errors import KnitoutError
from planner.knitout import parse_knitout
from planner.profile import MachineProfile

HEAD = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\n"


def encode(body: str, profile: MachineProfile | None = None, head: str = HEAD) -> bytes:
    return encode_dat(parse_knitout(head + body), profile, source="t.k")


# (body, knitout line of the refused operation, words the message must contain)
CASES = {
    "same-bed xfer": ("in 3\nknit + f1 3\nxfer f1 f2\n", 6, "both needles are on the front"),
    "same-bed split": ("in 3\nknit + f1 3\nsplit + b1 b2 3\n", 6, "both needles are on the back"),
    "knit on a slider": ("in 3\nknit + fs1 3\n", 5, "knit on slider fs1"),
    "tuck on a slider": ("in 3\ntuck - bs4 3\n", 5, "tuck on slider bs4"),
    "drop on a slider": ("drop fs2\n", 4, "drop on slider fs2"),
    "slider to slider": ("xfer fs1 bs1\n", 4, "slider to slider"),
    "three carriers": ("in 1 2\nin 3\nknit + f1 1 2 3\n", 6, "3 carriers (1 2 3)"),
    "three carriers in": ("in 1 2 3\n", 4, "3 carriers"),
    "carrier twice": ("in 3\nknit + f1 3 3\n", 5, "named twice"),
    "stitch number too high": ("x-stitch-number 300\n", 4, "stitch number must be"),
    "stitch number zero": ("x-stitch-number 0\n", 4, "1..120"),
    "speed too high": ("x-speed-number 16\n", 4, "speed number must be a whole number in 0..15"),
    "stitch pair not in table": ("stitch 7 7\n", 4, "not in the SWG stitch table"),
    "transfer at quarter rack": ("rack 0.25\nxfer f1 b1\n", 5, "only aligned at a whole racking"),
    "split at quarter rack": ("in 3\nrack -0.75\nsplit + f1 b2 3\n", 6,
                              "only aligned at a whole racking"),
    "half rack": ("rack 0.5\n", 4, "whole pitches or whole + 0.25"),
    "rack beyond limit": ("rack 5\n", 4, "racking limit ±4"),
    "not aligned": ("rack 1\nxfer f1 b1\n", 5, "not aligned at racking 1"),
    "unknown carrier": ("in 11\n", 4, "unknown carrier '11'"),
    "carrier not in": ("knit + f1 3\n", 4, "carrier 3 is not in"),
    "first use differs from in": ("in 3 4\nknit + f1 3\n", 5, "must name exactly the set"),
    "in twice": ("in 3\nin 3\n", 5, "already in"),
    "out never knitted": ("in 3\nout 3\n", 5, "never knitted"),
    "out inactive": ("out 3\n", 4, "carrier 3 is not in"),
    "out still hooked": ("inhook 3\nknit + f1 3\nout 3\n", 6, "releasehook 3 first"),
    "outhook hook busy": ("inhook 3\nknit + f1 3\nin 4\nknit + f2 4\nouthook 4\n", 8,
                          "hook holds 3"),
    "release wrong set": ("inhook 3\nknit + f1 3\nreleasehook 4\n", 6, "name exactly that set"),
    "release before knitting": ("inhook 3\nreleasehook 3\n", 5, "have not knitted yet"),
    "release without hook": ("in 3\nknit + f1 3\nreleasehook 3\n", 6, "holds nothing"),
    "inhook while hooked": ("inhook 3\nknit + f1 3\ninhook 4\n", 6, "still holds 3"),
    "carrier left in": ("in 3\nknit + f1 3\n", 5, "carrier 3 is still in at the end"),
    "split onto a slider": ("in 3\nknit + f1 3\nsplit + f1 bs1 3\n", 6, "split onto slider"),
    "sub roller": ("x-sub-roller-number 3\n", 4, "x-sub-roller-number"),
    "unknown extension": ("x-frobnicate 1\n", 4, "not an operation the SWG .dat encoder knows"),
    "keep outside the bed": ("drop f0\n", 4, "outside the bed 1..540"),
    "empty program": ("rack 1\n", 4, "no needle operations"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_refusal_names_the_line(case):
    body, line, words = CASES[case]
    with pytest.raises(DatEncodeError) as info:
        encode(body)
    assert isinstance(info.value, KnitoutError)
    assert info.value.line == line, str(info.value)
    assert str(info.value).startswith(f"t.k:{line}:")
    assert words in str(info.value)


def test_design_wider_than_the_bed():
    profile = MachineProfile(needles=20)
    body = "in 3\n" + "".join(f"knit + f{n} 3\n" for n in range(1, 25)) + "out 3\n"
    center = HEAD.replace("Keep", "Center")
    with pytest.raises(DatEncodeError) as info:
        encode(body, profile, head=center)
    assert info.value.line == 5 + 20  # knit + f21: the 21st needle
    assert "21 needles wide" in str(info.value) and "20-needle bed" in str(info.value)
    ok = "in 3\n" + "".join(f"knit + f{n} 3\n" for n in range(1, 21)) + "out 3\n"
    assert encode(ok, profile, head=center)  # exactly the bed is fine


def test_back_needles_count_at_their_racked_slot():
    profile = MachineProfile(needles=10)
    body = "in 3\nknit + f1 3\nrack 4\nknit + b7 3\nout 3\n"  # b7 at rack 4 sits in slot 11
    with pytest.raises(DatEncodeError, match="11 needles wide"):
        encode(body, profile, head=HEAD.replace("Keep", "Center"))


def test_carriers_header_must_be_the_swg_set():
    head = ";!knitout-2\n;;Carriers: 1 2 3\n"
    with pytest.raises(DatEncodeError) as info:
        encode("drop f1\n", head=head)
    assert info.value.line == 2 and "1 2 3 4 5 6 7 8 9 10" in str(info.value)


def test_bad_position_and_width_headers():
    with pytest.raises(DatEncodeError, match="Position header 'Middle'"):
        encode("drop f1\n", head=HEAD.replace("Keep", "Middle"))
    with pytest.raises(DatEncodeError, match="Width header 600 is outside 1..540"):
        encode("drop f1\n", head=HEAD + ";;Width: 600\n")


def test_profile_ranges_apply():
    profile = MachineProfile(stitch_range=(1, 50), stitch_number=5, speed_range=(0, 5))
    with pytest.raises(DatEncodeError, match="1..50"):
        encode("x-stitch-number 60\n", profile)
    with pytest.raises(DatEncodeError, match="0..5"):
        encode("x-speed-number 6\n", profile)
    with pytest.raises(DatEncodeError, match="unknown carrier '7'"):
        encode("in 7\n", MachineProfile(carriers=("1", "2", "3", "4", "5", "6")))


def test_kniterate_extension_is_ignored_with_a_warning():
    warnings: list[str] = []
    data = encode_dat(parse_knitout(HEAD + "x-carrier-spacing 3\ndrop f1\n"), warnings=warnings)
    assert data and warnings == ["line 4: x-carrier-spacing is a Kniterate extension; ignored "
                                 "for the SWG"]


def test_nothing_is_half_written_on_refusal():
    program = parse_knitout(HEAD + "in 3\nknit + f1 3\nxfer f1 f2\n")
    for _ in range(2):  # the same program fails the same way twice: no state kept
        with pytest.raises(DatEncodeError, match="t.k:6:"):
            encode_dat(program, source="t.k")
