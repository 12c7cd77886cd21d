"""Option-value encodings of dat-format.md §2.7: the doc's examples and inverse identities."""

from __future__ import annotations

import pytest

from drivers.shima import codes

RACKING_EXAMPLES = {  # R -> (L2, L3, L4), dat-format.md §2.7
    0: (0, 0, 10), 0.25: (0, 1, 10), 1: (0, 0, 11), 2: (1, 0, 11), 1.25: (0, 1, 11),
    -1: (1, 0, 10), -0.75: (1, 1, 10), 8: (7, 0, 11),
}


@pytest.mark.parametrize("racking", list(RACKING_EXAMPLES))
def test_racking_examples(racking):
    assert codes.racking_code(racking) == RACKING_EXAMPLES[racking]


def test_racking_round_trip_over_the_range():
    for quarters in range(-32, 33):
        r = quarters / 4
        if r % 1 in (0, 0.25):
            assert codes.racking_from_code(*codes.racking_code(r)) == r


@pytest.mark.parametrize(("carriers", "code"), [
    (("3",), 3), (("10",), 10), (("3", "4"), 34), (("3", "10"), 30), (("1", "10"), 110),
    (("10", "3"), 103), (("4", "3"), 43), (("1", "2"), 12), (("10", "1"), 101),
])
def test_carrier_codes(carriers, code):
    assert codes.carrier_code(carriers) == code
    assert codes.carriers_from_code(code) == carriers


def test_every_set_of_one_or_two_carriers_has_its_own_code():
    sets = [(a,) for a in codes.CARRIER_NAMES] + [
        (a, b) for a in codes.CARRIER_NAMES for b in codes.CARRIER_NAMES if a != b]
    found = {codes.carrier_code(s): s for s in sets}
    assert len(found) == len(sets) == 100
    assert max(found) + codes.GRIPPER_OUT <= 255  # gripper-out codes still fit a pixel
    assert codes.carriers_from_code(0) is None and codes.carriers_from_code(11) is None


def test_speed_codes():
    assert [codes.speed_code(s) for s in (0, 1, 15)] == [0, 11, 25]
    assert all(codes.speed_from_code(codes.speed_code(s)) == s for s in range(16))
    assert codes.speed_from_code(5) is None and codes.speed_from_code(26) is None


def test_stitch_table():
    assert codes.STITCH_TABLE[(-10, 10)] == 81 and codes.STITCH_TABLE[(25, 65)] == 100
    assert sorted(codes.STITCH_TABLE.values()) == list(range(81, 101))


def test_pair_colours_invert():
    assert {codes.PAIR_COLOUR[ops]: ops for ops in codes.PAIR_COLOUR} == codes.PAIR_OPS
    assert codes.PAIR_COLOUR[("knit", "knit")] == 3 and codes.PAIR_COLOUR[("tuck", "tuck")] == 88
