"""Option lines the encoder writes (dat-format.md §2.6): carriers, hooks, grippers, stitch,
speed, presser, pause, split / a-miss / slider flags, knit cancel and carriage moves."""

from __future__ import annotations

from drivers.shima import encode_dat, read_passes
from drivers.shima.container import decode_container
from drivers.shima.layout import left_value_x, right_value_x
from drivers.shima.passes import AMISS, MOVE, SPLIT, XFER, YARN
from planner.knitout import parse_knitout

HEAD = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\n"


def rows(body: str):
    data = encode_dat(parse_knitout(HEAD + body))
    frame, passes = read_passes(data)
    return data, frame, passes


def options(data: bytes, y: int) -> tuple[dict[int, int], dict[int, int]]:
    img = decode_container(data)
    n = img.shape[1] - 110
    left = {o: int(img[y, left_value_x(o)]) for o in range(1, 21) if img[y, left_value_x(o)]}
    right = {o: int(img[y, right_value_x(o, n)]) for o in range(1, 21)
             if img[y, right_value_x(o, n)]}
    return left, right


def test_hook_in_release_and_hook_out():
    data, _, passes = rows("inhook 3\nknit + f1 3\nknit + f2 3\nreleasehook 3\nknit - f2 3\n"
                           "knit - f1 3\nknit + f1 3\nknit + f2 3\nouthook 3\ndrop f1\ndrop f2\n")
    first = passes[0]
    assert (first.gripper, first.hook) == (3, 10)  # R10 gripper in, R15 hook in
    # the release goes the way of the hooked carrier's first pass (right); the carriage is on
    # the right after that pass, so an empty leftward move comes first
    assert [(p.kind, p.direction, p.carriers, p.hook) for p in passes[1:3]] == [
        (MOVE, "-", (), 0), (MOVE, "+", ("3",), 90)]
    assert options(data, 9)[1][3] == 255  # the empty move carries no yarn
    last_knit = passes[4]
    assert (last_knit.gripper, last_knit.hook) == (103, 20)  # out merged into the right pass


def test_carrier_pairs_and_ten():
    _, _, passes = rows("in 10 3\nknit + f1 10 3\nknit + f2 10 3\nout 10 3\nin 1 10\n"
                        "knit + f1 1 10\nout 1 10\nin 3 10\nknit + f1 3 10\nout 3 10\n"
                        "drop f1\ndrop f2\n")
    codes = [p.carrier_code for p in passes if p.kind == YARN]
    assert codes == [103, 110, 30]
    assert [p.gripper for p in passes if p.kind == YARN] == [103, 110, 30]
    # a pass that brought carriers in holds the gripper-in code, so each out is its own row
    assert [p.gripper for p in passes if p.kind == MOVE] == [203, 210, 130]


def test_stitch_speed_pause_and_presser():
    data, _, passes = rows("in 3\nx-stitch-number 33\nx-speed-number 4\nx-presser-mode on\n"
                           "knit + f1 3\npause\nknit - f1 3\nx-presser-mode auto\n"
                           "knit + b1 3\nrack 0.25\nknit - b1 3\nknit - f1 3\nrack 0\nout 3\n"
                           "drop f1\ndrop b1\n")
    left, right = options(data, 8)
    assert right[6] == 33 and left[5] == 14 and left[6] == 14 and right[11] == 101
    assert options(data, 9)[0][7] == 20  # pause before the second pass
    assert [p.presser for p in passes if p.kind == YARN] == [True, True, True, False]
    quarter = passes[3]
    assert quarter.colours == [3] and options(data, 11)[0][3] == 1  # knit f + b in one slot


def test_transfer_rows():
    data, _, passes = rows("in 3\nknit + f1 3\nknit + f2 3\nx-xfer-stitch-number 7\n"
                           "xfer f1 b1\nxfer f2 bs2\nxfer bs2 f2\nout 3\ndrop f2\ndrop b1\n")
    xfers = [p for p in passes if p.kind == XFER]
    assert [(p.slots, p.colours, p.slider) for p in xfers] == [
        ([0], [20], 0), ([1], [20], 1), ([1], [30], 3)]
    y = 8 + passes.index(xfers[0])
    left, right = options(data, y)
    assert decode_container(data)[y, 49] == 1  # no direction
    assert right[5] == 1  # knit cancel
    assert 3 not in right and right[6] == 7 and right[13] == 100  # R3 = 0; transfer stitch


def test_split_and_amiss_rows():
    data, _, passes = rows("in 3\nknit + f1 3\nsplit + f1 b1 3\namiss f2\nout 3\ndrop b1\n"
                           "drop f1\n")
    kinds = [p.kind for p in passes]
    assert SPLIT in kinds and AMISS in kinds
    ys = {p.kind: 8 + i for i, p in enumerate(passes)}
    assert options(data, ys[SPLIT])[0][12] == 10 and options(data, ys[AMISS])[0][12] == 20
    assert 3 not in options(data, ys[AMISS])[1]  # R3 = 0 on a-miss rows


def test_carriage_move_flag():
    _, _, passes = rows("in 3\nknit + f1 3\nknit + f2 3\nknit + f1 3\nout 3\ndrop f1\ndrop f2\n")
    assert passes[0].carriage_move  # the fixed rows leave the carriage on the right
    assert [p.kind for p in passes[:3]] == [YARN, MOVE, YARN]  # kickback in between
