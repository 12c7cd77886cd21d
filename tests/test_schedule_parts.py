"""Scheduler parts: layout identities, transfer moves on the virtual bed, the quick link test."""

from __future__ import annotations

import random

import numpy as np
import pytest

from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import KnitGraph
from planner.knitout.bed import VirtualBed
from planner.knitout.program import Instruction, Needle
from planner.profile import MachineProfile
from planner.schedule import ScheduleError
from planner.schedule import generators as gen
from planner.schedule.builder import Builder
from planner.schedule.layout import is_laid_out, layout_cycle
from planner.schedule.needles import home_of, needle_of, park_of
from planner.schedule.rows import links_sound
from planner.schedule.transfers import MovePlanner


def test_needle_homes_round_trip():
    for bed in "fb":
        for p in range(1, 20):
            n = needle_of(bed, p)
            assert home_of(n) == (bed, p)
            assert home_of(park_of(n)) == (bed, p)  # a parked loop keeps its home
            assert park_of(n).index == n.index and park_of(n).bed != n.bed


@pytest.mark.parametrize("m", [1, 2, 3, 7, 12, 25])
def test_cast_on_layout_is_balanced_and_centred(m):
    lay = layout_cycle([[] for _ in range(m)], anchor=100, needles=540, blocked=set(),
                       where="t")
    assert is_laid_out(lay.homes)
    fronts = [p for bed, p in lay.homes if bed == "f"]
    assert abs(2 * len(fronts) - m) <= 1
    assert abs(np.mean(fronts) - 100) <= 1


def test_layout_keeps_a_valid_layout_in_place():
    lay = layout_cycle([[] for _ in range(14)], anchor=80, needles=540, blocked=set(),
                       where="t")
    again = layout_cycle([[h] for h in lay.homes], anchor=10, needles=540, blocked=set(),
                         where="t")
    assert again.homes == lay.homes


def test_layout_of_random_wishes_is_always_valid():
    rng = random.Random(4)
    for _ in range(200):
        m = rng.randint(1, 30)
        desired = [[(rng.choice("fb"), rng.randint(40, 60))] * rng.randint(0, 2)
                   for _ in range(m)]
        lay = layout_cycle(desired, anchor=50, needles=540, blocked=set(), where="t")
        assert is_laid_out(lay.homes), (desired, lay.homes)
        assert len(set(lay.homes)) == m


def test_layout_avoids_other_tubes_and_the_bed_edge():
    blocked = {("f", p) for p in range(45, 56)} | {("b", q) for q in range(45, 56)}
    lay = layout_cycle([[("f", 50)], [("f", 51)], [("b", 51)], [("b", 50)]], anchor=50,
                       needles=540, blocked=blocked, where="t")
    assert not set(lay.homes) & blocked and is_laid_out(lay.homes)
    with pytest.raises(ScheduleError, match="row 9: a tube of 40 loops"):
        layout_cycle([[] for _ in range(40)], anchor=5, needles=30, blocked=set(),
                     where="row 9")


def run_moves_on_bed(profile: MachineProfile, start: list[Needle],
                     moves: list[tuple[Needle, Needle]]) -> VirtualBed:
    """Knit a loop on every start needle, plan the moves, run it all on the virtual bed."""
    b = Builder(profile, main="1", waste=None)
    b.inhook("1")
    for n in start:
        b.knit("+" if n.bed == "f" else "-", n, "1")
    b.release()
    loops = {n: 1 for n in start}
    MovePlanner(b, profile, loops).run_moves(moves, "test", {d for _, d in moves})
    bed = VirtualBed(profile)
    for ins in b.program.instructions:
        bed.execute(ins)
    assert bed.fabric.max_abs_rack <= profile.rack_limit
    assert {n for n, c in loops.items() if c} == set(bed.live_needles())
    return bed


@pytest.mark.parametrize("limit", [1, 2, 4])
@pytest.mark.parametrize("sliders", [True, False])
@pytest.mark.parametrize("shift", [-3, -1, 1, 2])
def test_shift_a_run_of_loops(limit, sliders, shift):
    profile = MachineProfile(rack_limit=limit, sliders=sliders)
    front = [needle_of("f", p) for p in range(50, 56)]
    back = [needle_of("b", q) for q in range(50, 56)]
    moves = [(n, needle_of("f", home_of(n)[1] + shift)) for n in front]
    try:
        bed = run_moves_on_bed(profile, front + back, moves)
    except ScheduleError as exc:  # allowed only where no route exists at all
        assert not sliders and limit == 1, exc
        return
    for _, dst in moves:
        assert len(bed.loops_on(dst)) == 1
    for n in back:
        assert len(bed.loops_on(n)) == 1


def test_decrease_stack_and_cross_bed_moves():
    profile = MachineProfile()
    a, b, c = needle_of("f", 50), needle_of("f", 51), needle_of("b", 51)
    bed = run_moves_on_bed(profile, [a, b, c], [(b, a), (c, needle_of("f", 52))])
    assert len(bed.loops_on(a)) == 2
    assert len(bed.loops_on(needle_of("f", 52))) == 1


def test_stack_beyond_limit_is_refused():
    profile = MachineProfile(max_stacked=2)
    a, b, c = needle_of("f", 50), needle_of("f", 51), needle_of("f", 52)
    b_ = Builder(profile, main="1", waste=None)
    planner = MovePlanner(b_, profile, {a: 2, b: 1, c: 1})
    with pytest.raises(ScheduleError, match="block each other"):
        planner.run_moves([(b, a)], "row 3", {a})


def corrupted(g: KnitGraph, rng: random.Random) -> KnitGraph:
    arrays = {k: getattr(g, k).copy() for k in ("row_in", "row_out", "col_in", "col_out")}
    name = rng.choice(list(arrays))
    arr = arrays[name].reshape(-1)
    i = rng.randrange(arr.size)
    arr[i] = rng.randrange(-1, g.n)
    return KnitGraph(g.positions, arrays["row_in"], arrays["row_out"], arrays["col_in"],
                     arrays["col_out"])


def test_quick_link_test_agrees_with_the_knittability_check():
    rng = random.Random(7)
    bases = [gen.taper([10, 12, 10]), gen.heel(12, 2, [7, 5], 1), gen.split(8, 2, 2)]
    for _ in range(300):
        g = corrupted(rng.choice(bases), rng)
        report = check_knitgraph(g)
        assert links_sound(g, g.rows()) == (not report.problems), report.lines()


def test_builder_writes_inhook_before_the_first_stitch_only():
    b = Builder(MachineProfile(), main="1", waste=None)
    b.inhook("1")
    b.xfer(Needle("f", 2), Needle("b", 2))
    b.knit("+", Needle("f", 4), "1")
    ops = [ins.op for ins in b.program.instructions]
    assert ops.index("xfer") < ops.index("inhook") < ops.index("knit")
    assert b.program.instructions[ops.index("inhook")] == Instruction("inhook", carriers=("1",))
