"""Yarn-hook and carrier discipline of the scheduler (issue 11, item 1), read off the program
text independently of the virtual bed: a new yarn's first pass runs away from the hook, nothing
is knit on the hook's side of its first stitch before ``releasehook``, the hook lets go when
that pass ends, and no carrier floats farther than the profile's ``max_float``."""

from __future__ import annotations

import pytest
from test_schedule_planned import far_short_row, proved

from planner.knitout.program import Program
from planner.profile import MachineProfile
from planner.schedule import generators as gen

LOOP_OPS = ("knit", "tuck", "split")


def hook_spans(program: Program) -> list[list]:
    """For each ``inhook``: the instructions with carriers up to its ``releasehook``."""
    spans, current = [], None
    for ins in program.instructions:
        if ins.op == "inhook":
            current = []
            spans.append(current)
        elif ins.op == "releasehook":
            current = None
        elif current is not None and ins.carriers and ins.needle is not None:
            current.append(ins)
    return spans


def check_hook(program: Program, side: str = "right") -> int:
    away, sign = ("-", 1) if side == "right" else ("+", -1)
    spans = hook_spans(program)
    for span in spans:
        loops = [ins for ins in span if ins.op in LOOP_OPS]
        assert loops, "a releasehook before the yarn made a loop"
        first = loops[0]
        assert first.direction == away, f"first loop {first.needle} made {first.direction}"
        for ins in span:
            assert (ins.needle.index - first.needle.index) * sign <= 0, \
                f"{ins.op} {ins.needle} on the hook's side of {first.needle} before releasehook"
            assert ins.direction == away, "the yarn turned before the hook let go"
    return len(spans)


@pytest.mark.parametrize("name", sorted(gen.SAMPLES))
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_every_yarn_comes_in_away_from_the_hook(name, finish):
    result, _ = proved(gen.SAMPLES[name](), finish=finish)
    assert check_hook(result.program) == result.yarns


@pytest.mark.parametrize("name", ["tube", "heel", "split", "lone-start"])
def test_a_left_hand_hook_mirrors_the_discipline(name):
    profile = MachineProfile(hook_side="left")
    result, _ = proved(gen.SAMPLES[name](), profile)  # our bed checks the mirrored rule
    assert check_hook(result.program, "left") == result.yarns


def carrier_floats(program: Program) -> int:
    """Longest jump between consecutive stitches of one carrier, anywhere in the program."""
    last: dict[str, int] = {}
    longest = 0
    for ins in program.instructions:
        if ins.op in LOOP_OPS and ins.carriers:
            c = ins.carriers[0]
            if c in last:
                longest = max(longest, abs(ins.needle.index - last[c]))
            last[c] = ins.needle.index
    return longest


@pytest.mark.parametrize("max_float", [20, 12])
def test_far_rows_take_a_fresh_carrier_not_a_long_float(max_float):
    # the short rows sit half way round the tube: the yarn is cut and a fresh one comes in;
    # the carrier it leaves still holds its last loop far away, so the next carrier is used
    profile = MachineProfile(max_float=max_float)
    result, _ = proved(far_short_row(), profile)
    assert result.yarns >= 2
    carriers = {ins.carriers[0] for ins in result.program.instructions if ins.op == "inhook"}
    assert len(carriers) >= 2
    assert all(result.program.headers[f"Yarn-{c}"] == "main" for c in carriers)
    assert carrier_floats(result.program) <= max_float


def test_one_carrier_and_a_far_row_is_a_clear_error():
    # the only carrier's yarn still holds its last loop half way round the tube: re-using it
    # there is the long float the peer and the bed refuse; the message says what to change
    from planner.schedule import ScheduleError, schedule_knitgraph

    with pytest.raises(ScheduleError, match=r"every carrier's yarn holds a loop more than 20 "
                                            r"needles .* raise max_float or add carriers"):
        schedule_knitgraph(far_short_row(), MachineProfile(carriers=("1",)))
