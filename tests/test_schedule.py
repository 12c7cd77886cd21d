"""Scheduler: the required shapes pass the virtual-bed check and the fidelity proof."""

from __future__ import annotations

import time

import pytest
from material import KNITGRAPHS

from planner.knitgraph import read_knitgraph
from planner.knitgraph.graph import KnitGraph
from planner.knitout.bed import PassCounter, VirtualBed, count_passes
from planner.knitout.fabric import Fabric
from planner.knitout.reader import parse_knitout
from planner.knitout.writer import knitout_text
from planner.profile import MachineProfile
from planner.schedule import HelixError, ScheduleError, schedule_knitgraph
from planner.schedule import generators as gen
from planner.schedule.fidelity import FidelityReport, prove_fidelity
from planner.schedule.scheduler import ScheduleResult


def scheduled(graph: KnitGraph, profile: MachineProfile | None = None, finish: str = "bind-off"
              ) -> tuple[ScheduleResult, Fabric, FidelityReport]:
    profile = profile or MachineProfile()
    result = schedule_knitgraph(graph, profile, finish=finish)
    # check the program as written to text and read back, as the machine would get it
    program = parse_knitout(knitout_text(result.program), source="scheduled.k")
    fabric = VirtualBed(profile, source="scheduled.k").run(program)
    report = prove_fidelity(graph, program, profile, fabric=fabric)
    assert report.nodes == graph.n
    assert report.wale_links == len(graph.wale_edges())
    assert report.course_links == len(graph.course_edges())
    assert fabric.max_abs_rack <= profile.rack_limit
    assert result.passes == fabric.passes == count_passes(program.instructions)
    assert result.transfers == fabric.transfers
    return result, fabric, report


def transfer_passes(program) -> int:
    counter = PassCounter()
    return sum(1 for ins in program.instructions if counter.feed(ins) and ins.op == "xfer")


def node_parents(fabric: Fabric, result: ScheduleResult, v: int) -> set[int]:
    """Nodes whose loops node v's course-1 loop is pulled through."""
    op_node = {op: u for u, (op1, op2) in result.node_ops.items() for op in (op1, op2)}
    node_of = {lp.id: op_node[lp.op_index] for lp in fabric.loops if lp.op_index in op_node}
    first = fabric.by_op_index()[result.node_ops[v][0]]
    return {node_of[p] for p in first.parents if p in node_of}


@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_straight_tube(finish):
    g = gen.tube(12, 6)
    result, fabric, report = scheduled(g, finish=finish)
    text = knitout_text(result.program)
    assert text.startswith(";!knitout-2\n;;Machine: SWG091N2\n;;Gauge: 15\n")
    assert ";;Carriers: 1 2 3 4 5 6 7 8 9 10\n" in text and ";;Position: Keep\n" in text
    assert ";;Yarn-1: main" in text and "x-stitch-number 5" in text and "x-speed-number 0" in text
    assert ";row 0 (closed, 12 nodes): course 1 of 2" in text
    # a straight tube needs no transfer for its body: only the bind-off moves loops
    if finish == "waste":
        assert result.transfers == 0
        assert len(fabric.drops) == 12
    # every knit of the body is at half gauge: front even, back odd needles
    for lp in fabric.loops:
        if lp.kind == "knit" and lp.op_index in {o for ops in result.node_ops.values()
                                                  for o in ops}:
            assert lp.needle.index % 2 == (0 if lp.needle.bed == "f" else 1)
    assert report.row_changes == 5  # the yarn goes up five times between six rows


def test_tube_with_decreases_to_a_narrower_tube():
    g = gen.taper([20, 20, 18, 16, 14, 14])
    result, fabric, _ = scheduled(g)
    decreases = [v for v in range(g.n) if (g.col_in[v] >= 0).sum() == 2]
    assert len(decreases) == 6
    for v in decreases:  # two loops stacked on one needle, knit together
        assert node_parents(fabric, result, v) == {int(u) for u in g.col_in[v]}
    assert result.transfers > 0 and result.max_rack <= 4


def test_tube_with_short_rows_heel():
    g = gen.heel(16, 2, [11, 9, 7, 5], 2)
    result, fabric, _ = scheduled(g)
    text = knitout_text(result.program)
    assert "(short row, 11 nodes)" in text
    turns = [lp for lp in fabric.loops if lp.kind == "tuck" and lp.op_index not in
             {o for ops in result.node_ops.values() for o in ops}]
    assert turns, "short rows turn with a tuck on the next needle"
    assert all(fabric.children().get(t.id) for t in turns)  # each turn tuck is knit in later


def test_one_to_two_split():
    g = gen.split(16, 3, 3)
    result, fabric, _ = scheduled(g)
    assert result.yarns == 2  # the second branch gets its own yarn
    # while the first branch is knit, the other branch's loops wait beside it on the bed
    rows = g.rows()
    row_of = g.row_of()
    first_ops = {r: min(result.node_ops[v][0] for v in rows[r]) for r in range(len(rows))}
    branch_starts = sorted((first_ops[r], r) for r in range(len(rows))
                           if len(rows[r]) == 8 and (g.col_in[rows[r][0]] >= 0).any()
                           and len(rows[row_of[int(g.col_in[rows[r][0]][0])]]) == 16)
    (op_a, row_a), (_, row_b) = branch_starts
    bed = VirtualBed(MachineProfile())
    for ins in result.program.instructions[:op_a + 1]:
        bed.execute(ins)
    # two tubes of 8 loops (4 per bed), side by side with an empty logical needle between
    # them on each bed (layout.TUBE_GAP), so the branches are not knit together
    for side in ("f", "b"):
        idx = sorted(n.index for n in bed.live_needles() if n.bed == side)
        assert len(idx) == 8
        gaps = [b - a for a, b in zip(idx, idx[1:], strict=False)]
        assert sorted(gaps)[-1] >= 4 and sorted(gaps)[:-1] == [2] * 6, (side, idx)


def test_two_to_one_merge():
    scheduled(gen.merge(8, 3, 3))


def test_increases_use_split_and_hold():
    g = gen.taper([8, 10, 12, 14])
    result, fabric, _ = scheduled(g)
    splits = [lp for lp in fabric.loops if lp.kind == "split"]
    assert len(splits) == 6


def test_cap_closes():
    g = gen.taper([16, 16, 12, 8, 6])
    result, _, _ = scheduled(g)
    assert "closing bind-off of 6 loops" in knitout_text(result.program)


def test_racking_limit_one_still_schedules_a_mild_taper():
    g = gen.taper([20, 20, 18, 16, 14, 14])
    wide, _, _ = scheduled(g, MachineProfile(rack_limit=4, sliders=False))
    tight, fabric, _ = scheduled(g, MachineProfile(rack_limit=1, sliders=False))
    assert fabric.max_abs_rack <= 1
    assert tight.transfers > wide.transfers  # the loops go the long way round
    assert transfer_passes(tight.program) > transfer_passes(wide.program)
    scheduled(g, MachineProfile(rack_limit=1))  # with sliders as well


def test_racking_limit_zero_says_which_course():
    with pytest.raises(ScheduleError, match=r"knit-graph row \d+: .*rack_limit is 0"):
        schedule_knitgraph(gen.taper([12, 12, 10, 10]), MachineProfile(rack_limit=0))


def test_helix_is_refused_quickly():
    t0 = time.perf_counter()
    with pytest.raises(HelixError, match="helix"):
        schedule_knitgraph(gen.helix(8, 4), MachineProfile())
    assert time.perf_counter() - t0 < 5


def test_decrease_needs_two_loops_per_needle():
    with pytest.raises(ScheduleError, match=r"row \d+: node \d+ is a decrease .* max_stacked is 1"):
        schedule_knitgraph(gen.taper([12, 12, 10]), MachineProfile(max_stacked=1))


def test_tube_too_wide_for_the_bed():
    with pytest.raises(ScheduleError, match=r"row 0: a tube of 30 loops .* 20 needles"):
        schedule_knitgraph(gen.tube(30, 2), MachineProfile(needles=20))


def test_flat_open_rows_are_cast_on_as_a_sheet():
    # an open row with no wale parents is cast on there and back; the rows above follow
    gm = gen.GraphMaker()
    a = gm.row(6, 0.0, closed=False)
    b = gm.row(6, 1.0, closed=False)
    gm.connect(a, b)
    g = gm.graph()
    result, fabric, report = scheduled(g)
    assert report.course_links == 10 and report.wale_links == 6
    assert fabric.max_abs_rack <= 4


def test_bad_finish_and_waste_without_second_carrier():
    with pytest.raises(ScheduleError, match="unknown finish 'glue'"):
        schedule_knitgraph(gen.tube(6, 2), MachineProfile(), finish="glue")
    with pytest.raises(ScheduleError, match="second carrier"):
        schedule_knitgraph(gen.tube(6, 2), MachineProfile(carriers=("1",)), finish="waste")


@pytest.mark.parametrize("name", ["sock-cut", "elbow"])
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_shared_graphs(name, finish):
    g = read_knitgraph(KNITGRAPHS / f"{name}.txt")
    result, fabric, _ = scheduled(g, finish=finish)
    assert result.max_rack <= 4
    assert max(len(lp.parents) for lp in fabric.loops) <= 2
