"""Virtual V-bed: loops and parents, passes, and every machine rule it enforces."""

from __future__ import annotations

import pytest

from planner.errors import KnitoutError
from planner.knitout.bed import BedError, VirtualBed, count_passes
from planner.knitout.program import Instruction, Needle
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile

HEAD = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n"


def run(body: str, profile: MachineProfile | None = None):
    bed = VirtualBed(profile or MachineProfile(), source="t.k")
    return bed, bed.run(parse_knitout(HEAD + body, source="t.k"))


def fails(body: str, *words: str, line: int | None = None,
          profile: MachineProfile | None = None) -> BedError:
    with pytest.raises(BedError) as info:
        run(body, profile)
    msg = str(info.value)
    for w in words:
        assert w in msg, msg
    if line is not None:
        assert info.value.line == line, msg
    assert isinstance(info.value, KnitoutError)
    return info.value


# a small tube: tuck cast-on (the yarn comes in from the hook at the right, so leftward first;
# the hook lets go before the yarn turns), two courses in the round, then carrier out and drop
TUBE = """inhook 3
tuck - f4 3
tuck - f2 3
releasehook 3
tuck + b1 3
tuck + b3 3
knit - f4 3
knit - f2 3
knit + b1 3
knit + b3 3
outhook 3
drop f2
drop f4
drop b3
drop b1
"""


def test_loops_record_parents_and_passes():
    bed, fabric = run(TUBE)
    kinds = [lp.kind for lp in fabric.loops]
    assert kinds == ["tuck"] * 4 + ["knit"] * 4
    knit_f4 = fabric.loops[4]
    assert knit_f4.needle == Needle("f", 4)
    assert fabric.loops[knit_f4.parents[0]].needle == Needle("f", 4)
    assert knit_f4.line == 9  # the magic line and one header come first
    # passes: tuck -, tuck +, knit -, knit +, drops
    assert fabric.passes == 5
    assert [lp.pass_index for lp in fabric.loops] == [0, 0, 1, 1, 2, 2, 3, 3]
    assert fabric.children()[0] == [4]
    assert fabric.dropped() == {4, 5, 6, 7}
    assert bed.carriers_in == () and bed.hooked == () and bed.live_needles() == []


def test_count_passes_matches_bed():
    program = parse_knitout(HEAD + TUBE)
    _, fabric = run(TUBE)
    assert count_passes(program.instructions) == fabric.passes


def test_pass_breaks_when_needles_go_backwards():
    body = "inhook 3\nknit - f4 3\nknit - f2 3\nknit - f3 3\nreleasehook 3\nouthook 3\n"
    body += "drop f3\ndrop f2\ndrop f4\n"
    _, fabric = run(body)
    assert fabric.passes == 3  # f4 f2 | f3 | drops


def test_transfer_moves_loops_and_stacks():
    body = ("inhook 3\nknit - f4 3\nknit - f2 3\nreleasehook 3\nrack 2\nxfer f4 b2\n"
            "rack 0\nxfer b2 f2\nknit + f2 3\nouthook 3\ndrop f2\n")
    _, fabric = run(body)
    assert fabric.transfers == 2
    assert fabric.max_abs_rack == 2
    dec = fabric.loops[2]
    assert set(dec.parents) == {0, 1}  # a decrease: one loop pulled through two


def test_split_moves_old_loop_and_forms_new():
    body = ("inhook 3\nknit - f2 3\nsplit + f2 b2 3\nreleasehook 3\nknit + b2 3\n"
            "outhook 3\ndrop f2\ndrop b2\n")
    _, fabric = run(body)
    assert fabric.loops[1].kind == "split" and fabric.loops[1].parents == (0,)
    assert fabric.loops[2].parents == (0,)  # the old loop went to b2
    assert fabric.transfers == 0


def test_errors_name_line_and_say_what():
    fails("knit + f2 3\n", "carrier 3 is not in", line=3)
    fails("inhook 3\nknit - f0 3\n", "outside the bed", line=4)
    fails("inhook 3\nknit - f541 3\n", "outside the bed")
    fails("inhook 33\n", "unknown carrier '33'")
    fails("inhook 3\nknit - fs4 3\n", "slider")
    fails("inhook 3\ntuck - bs4 3\n", "slider")
    fails("rack 5\n", "beyond", "±4")
    fails("rack 0.5\n", "quarter pitch")
    fails("rack 0.25\nxfer f2 b2\n", "fractional racking")
    fails("rack 1\nxfer f2 b2\n", "not aligned", "rack 0")
    fails("xfer f2 f3\n", "one bed")
    fails("xfer fs2 bs2\n", "slider to slider")
    fails("releasehook 3\n", "without an 'inhook'")
    fails("inhook 3\nreleasehook 3\n", "before carriers 3 made a stitch")
    fails("inhook 3\ninhook 4\n", "hook still holds carriers 3")
    fails("inhook 3\nknit - f2 3\nreleasehook 3\ninhook 3\n", "already in")
    fails("inhook 3\nknit - f2 3\nouthook 3\n", "hook still holds")
    fails("inhook 3\nknit - f2 3\nout 3\n", "on the hook")
    fails("inhook 3\nknit - f2 3\nreleasehook 3\n", "carriers 3 are still in")
    fails("inhook 3\nknit - f2 3\nreleasehook 3\nouthook 3\n", "still hold loops", "f2")
    fails("inhook 3\nknit - f2 3\n", "still on the yarn inserting hook")
    fails("inhook 3 4 5\nknit - f2 3 4 5\n", "plates at most 2")
    fails("in 3\nouthook 3\n", "never made a loop")


def test_stacking_limit():
    body = "inhook 3\ntuck - f2 3\ntuck + f2 3\ntuck + f2 3\n"
    fails(body, "3 loops on f2", "at most 2", line=6)
    # a profile that allows 3
    with pytest.raises(BedError, match="still on the yarn inserting hook"):
        run(body, MachineProfile(max_stacked=3))


def test_rack_limit_from_profile():
    fails("rack 2\n", "beyond", "±1", profile=MachineProfile(rack_limit=1))
    run("rack -1\nrack 0\n", MachineProfile(rack_limit=1))


def test_drop_of_fabric_loop_while_its_yarn_is_in():
    body = "inhook 3\nknit - f2 3\nknit + f2 3\nreleasehook 3\ndrop f2\n"
    fails(body, "ladder", "carrier 3", line=7)


def test_drop_of_tuck_is_allowed_while_yarn_in():
    body = ("inhook 3\ntuck - f4 3\nknit - f2 3\nreleasehook 3\ndrop f4\nouthook 3\n"
            "drop f2\n")
    _, fabric = run(body)
    assert fabric.drops[0].loops == (0,)


def test_execute_without_line_uses_override():
    bed = VirtualBed(MachineProfile())
    with pytest.raises(BedError) as info:
        bed.execute(Instruction("knit", "+", Needle("f", 1), carriers=("3",)), line=42)
    assert info.value.line == 42


def test_stitch_and_speed_numbers_checked_against_profile():
    fails("x-stitch-number 200\n", "stitch_range 1..120")
    fails("x-speed-number 16\n", "speed_range 0..15")


@pytest.mark.parametrize("body, rule", [
    ("knit + f2 3\n", "carrier"),
    ("inhook 3\nknit - f0 3\n", "needle"),
    ("inhook 3\nknit - fs4 3\n", "slider"),
    ("rack 5\n", "rack"),
    ("rack 1\nxfer f2 b2\n", "transfer"),
    ("inhook 3\ntuck - f2 3\ntuck + f2 3\ntuck + f2 3\n", "stack"),
    ("inhook 3\nknit - f2 3\nknit + f2 3\nreleasehook 3\ndrop f2\n", "drop"),
    ("releasehook 3\n", "hook"),
    ("x-speed-number 16\n", "range"),
    ("inhook 3\nknit - f2 3\nreleasehook 3\n", "end"),
])
def test_errors_carry_the_rule(body, rule):
    assert fails(body).rule == rule


# -- yarn inserting hook and floats (issue 11): the bed refuses what the peer model refuses --

def test_first_pass_after_inhook_must_run_away_from_the_hook():
    err = fails("inhook 3\ntuck + f258 3\n", "first pass must run away from it ('-')",
                "right end", line=4)
    assert err.rule == "hook"
    # a left-hand hook mirrors the rule
    fails("inhook 3\ntuck - f258 3\n", "('+')", profile=MachineProfile(hook_side="left"))
    run("inhook 3\ntuck + f4 3\ntuck + f6 3\nreleasehook 3\nouthook 3\ndrop f4\ndrop f6\n",
        MachineProfile(hook_side="left"))


def test_no_stitch_on_the_hook_side_of_the_first_stitch_before_releasehook():
    err = fails("inhook 3\ntuck - f258 3\ntuck + f262 3\n", "f262 is right of f258",
                "'releasehook 3'", line=5)
    assert err.rule == "hook"
    # a back needle counts at its racked slot: b259 at racking 0 is right of f258
    fails("inhook 3\ntuck - f258 3\ntuck + b259 3\n", "b259 is right of f258")
    fails("inhook 3\ntuck - f258 3\nmiss + f260 3\n", "f260 is right of f258")
    # after the release the yarn may turn and go on rightward
    run("inhook 3\ntuck - f258 3\nreleasehook 3\ntuck + f262 3\nouthook 3\n"
        "drop f258\ndrop f262\n")


def test_no_transfer_or_drop_within_the_hooks_reach():
    body = "inhook 3\nknit - f10 3\nknit - f8 3\nxfer f8 b8\n"
    run(body + "releasehook 3\nouthook 3\ndrop f10\ndrop b8\n")  # f8 is left of the hook
    err = fails("inhook 3\nknit - f10 3\nrack 2\nxfer f12 b10\n", "within the yarn inserting "
                "hook's reach", "5 needles right of f10", line=6)
    assert err.rule == "hook"
    fails("inhook 3\ntuck - f10 3\ndrop f14\n", "hook's reach")
    # beyond the reach the needles are free (a profile with a short hook)
    run("inhook 3\ntuck - f10 3\ndrop f14\nreleasehook 3\nouthook 3\ndrop f10\n",
        MachineProfile(hook_reach=3))


def test_long_float_is_refused_naming_both_needles():
    base = "inhook 3\ntuck - f40 3\nreleasehook 3\n"
    err = fails(base + "tuck + f62 3\n", "float 22 needles", "f40 to f62", "max_float is 20",
                line=6)
    assert err.rule == "float"
    run(base + "tuck + f60 3\nouthook 3\ndrop f40\ndrop f60\n")  # 20 slots: the limit
    run(base + "tuck + f62 3\nouthook 3\ndrop f40\ndrop f62\n", MachineProfile(max_float=30))
    # the float is measured from where the loop is now: moved next to the new stitch, fine
    run(base + "rack 0\nxfer f40 b40\nrack -4\nxfer b40 f36\nrack 0\n"
        "tuck + f50 3\nouthook 3\ndrop f36\ndrop f50\n")
    # a loop another yarn knits through is fabric, not a held yarn end: no float from it
    run(base + "inhook 4\nknit - f40 4\nreleasehook 4\ntuck + f80 3\nouthook 3\n"
        "outhook 4\ndrop f40\ndrop f80\n")


def test_a_carrier_yarn_is_one_strand_across_outhook_and_inhook():
    # the carrier comes back in far from its last loop still on the needles: a long float
    body = ("inhook 3\ntuck - f40 3\nreleasehook 3\nouthook 3\ninhook 3\ntuck - f100 3\n")
    err = fails(body, "carrier 3 would float 60 needles", line=8)
    assert err.rule == "float"
    # another carrier starts there freely
    run("inhook 3\ntuck - f40 3\nreleasehook 3\nouthook 3\ninhook 4\ntuck - f100 4\n"
        "releasehook 4\nouthook 4\ndrop f40\ndrop f100\n")


def test_profile_without_hook_keys_gets_the_stated_defaults():
    p = MachineProfile()
    assert (p.hook_side, p.hook_reach, p.max_float) == ("right", 5, 20)
