"""A branch leaving a tube: the loops left behind stay on their needles, the branch moves aside.

The trunk is cast on in the layout convention (``planner.schedule.layout``): a tube of
``around`` nodes has its first ``a = around / 2`` nodes on the front run, left to right, the
rest on the back run, right to left. A branch of ``take`` nodes starting at ``a - take / 2``
takes the right end of both runs, so what is left is already a balanced, aligned layout and
need not move. The branch is a laid-out tube too, but one needle from the rest: to keep
``TUBE_GAP`` (1 logical needle = 2 needles at half gauge) empty between the two, one of them
shifts one logical needle. A shift of 2 needles along a bed costs each loop, at any rack limit
>= 1, one round trip through the facing slider (2 transfers) on a machine with sliders, or
without them at most a walk over the hooks half gauge leaves empty (``f 2p -> b 2p -> f 2p+1
-> b 2p+2 -> f 2p+2`` at rackings 0, 1, -1, 0: 4 transfers). So moving the branch costs at most
``2 * take`` (``4 * take``) transfers, while moving the rest instead (what the scheduler did
before) costs at least ``2 * (around - take)``: more, with sliders, as soon as the branch is
the smaller part. The waste finish adds no transfers, so the program's transfers are those of
the split row.
"""

from __future__ import annotations

import pytest

from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitout.bed import VirtualBed
from planner.knitout.program import Needle
from planner.profile import MachineProfile
from planner.schedule import ScheduleResult, schedule_knitgraph
from planner.schedule import generators as gen
from planner.schedule.fidelity import prove_fidelity
from planner.schedule.layout import is_laid_out, layout_cycle


def needle(result: ScheduleResult, v: int, course: int) -> Needle:
    return result.program.instructions[result.node_ops[v][course - 1]].needle


def parts(g: KnitGraph, trunk: int) -> tuple[list[int], list[list[int]]]:
    """The trunk's top row and the first rows of the two tubes above it."""
    rows = g.rows()
    top = rows[trunk - 1]
    above = [r for r in rows if g.col_in[r[0], 0] in set(top)]
    return top, above


@pytest.mark.parametrize("profile", [MachineProfile(), MachineProfile(rack_limit=1,
                                                                      sliders=False)],
                         ids=["swg-rack4", "rack1-no-sliders"])
@pytest.mark.parametrize("around,take", [(24, 6), (40, 8), (30, 12)])
def test_rest_of_the_tube_stays_where_a_branch_leaves(profile, around, take):
    trunk, a = 3, around // 2
    g = gen.side_branch(around, trunk, a - take // 2, take, rows=2)
    result = schedule_knitgraph(g, profile, finish="waste")
    fabric = VirtualBed(profile).run(result.program)
    prove_fidelity(g, result.program, profile, fabric=fabric)
    assert fabric.max_abs_rack <= profile.rack_limit

    top, above = parts(g, trunk)
    assert sorted(len(r) for r in above) == [take, around - take]
    branch = set(min(above, key=len))
    rest = max(above, key=len)
    # the set-up holds: the branch's parents are the right end of both beds' runs
    at = {u: needle(result, u, 2) for u in top}
    for bed in "fb":
        on_bed = sorted((n.index, u) for u, n in at.items() if n.bed == bed)
        ends = {u for _, u in on_bed[-take // 2:]}
        assert ends == {int(g.col_in[v, 0]) for v in branch
                        if at[int(g.col_in[v, 0])].bed == bed}
    # the rest stays: each node is knit on the needle its parent's loop was left on
    for v in rest:
        u = int(g.col_in[v, 0])
        assert g.col_in[v, 1] == NONE
        assert needle(result, v, 1) == at[u], (v, u)
    per_loop = 2 if profile.sliders else 4
    assert result.transfers <= per_loop * take
    if profile.sliders:
        assert result.transfers < 2 * (around - take)
    assert result.transfers > 0  # the gap between the tubes is kept: something moved


def test_weighed_split_keeps_the_unbalanced_rest_in_place():
    """A tube of 24 (front 10…21, back 21…10) loses a branch of 8 front loops (10…17): the rest
    has 4 front loops and 12 back. A balanced layout of 16 slots has runs of 8, so at least 4
    back loops must cross to the front; the best keeps the 4 front loops and 8 back loops
    (the back run) in place: 12 stay. Weighing the run splits finds it; the first split (the
    front run from the first front loop) cannot line its runs up with both and keeps fewer."""
    desired = [[("f", p)] for p in range(18, 22)] + [[("b", q)] for q in range(21, 9, -1)]

    def stay(weigh: bool) -> int:
        lay = layout_cycle(desired, anchor=16, needles=540, blocked=set(), where="t",
                           weigh_splits=weigh)
        assert is_laid_out(lay.homes) and len(set(lay.homes)) == len(desired)
        return sum(1 for d, h in zip(desired, lay.homes, strict=True) if h == d[0])

    front_loops, run = 4, len(desired) // 2
    assert stay(True) == front_loops + run
    assert stay(False) < stay(True)
