"""Structures the real planners make (s2 on the shared meshes) that hand-made tubes lack.

A lone node with no wale parents that a later course takes in; a node without parents in the
middle of a row; a short row across the crotch of a split, over two stretches of its tube (these
three were refused before); a short row whose wales cross (an increase's two children on either
side of a neighbour's, as s2 traced the sock's heel); a short row that takes a lone node's loop
besides its tube's, or an arc of each of two branch tubes (refused before as "loops from 2
separate tubes"). Small generated versions, and the planned graphs themselves
(``tests/data/schedule-*.txt``, written by ``knit-station plan --strategy s2`` at the period in
the name; ``bunny-tips``: bunny-open-base.obj, ``--start 0 --end-tips``, period 4.4215).
Every program passes the virtual-bed check and the fidelity proof.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from planner.knitgraph import read_knitgraph
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import KnitGraph
from planner.knitout.bed import VirtualBed
from planner.profile import MachineProfile
from planner.schedule import ScheduleError, ScheduleResult, schedule_knitgraph
from planner.schedule import generators as gen
from planner.schedule.fidelity import FidelityReport, prove_fidelity
from planner.schedule.generators import GraphMaker
from planner.schedule.scheduler import MAX_FLOAT

DATA = Path(__file__).parent / "data"


def proved(g: KnitGraph, profile: MachineProfile | None = None, finish: str = "bind-off"
           ) -> tuple[ScheduleResult, FidelityReport]:
    profile = profile or MachineProfile()
    assert check_knitgraph(g).ok
    result = schedule_knitgraph(g, profile, finish=finish)
    fabric = VirtualBed(profile).run(result.program)
    report = prove_fidelity(g, result.program, profile, fabric=fabric)
    assert report.wale_links == len(g.wale_edges())
    assert report.course_links == len(g.course_edges())
    assert fabric.max_abs_rack <= profile.rack_limit
    return result, report


def _tube_rows(gm: GraphMaker, width: int, count: int, y0: float = 0.0) -> list[list[int]]:
    rows = [gm.row(width, y0, closed=True)]
    for k in range(1, count):
        rows.append(gm.row(width, y0 + k, closed=True))
        gm.connect(rows[-2], rows[-1])
    return rows


def lone_node_taken_in() -> KnitGraph:
    """A one-node open row without parents; the next course takes its loop in (a merge)."""
    gm = GraphMaker()
    below = _tube_rows(gm, 8, 2)[-1]
    lone = gm.row(1, 1.5, closed=False)
    row = gm.row(9, 2.0, closed=True)
    for i in range(4):
        gm.wale(below[i], row[i])
    gm.wale(lone[0], row[4])
    for i in range(4, 8):
        gm.wale(below[i], row[i + 1])
    top = gm.row(9, 3.0, closed=True)
    gm.connect(row, top)
    return gm.graph()


def made_in_the_row() -> KnitGraph:
    """A closed row with one node that has no wale parent (a wale starts there), and a short row
    that ends on such a node."""
    gm = GraphMaker()
    below = _tube_rows(gm, 8, 2)[-1]
    row = gm.row(9, 2.0, closed=True)
    for i in range(4):
        gm.wale(below[i], row[i])
    for i in range(4, 8):
        gm.wale(below[i], row[i + 1])  # row[4] has no parent
    short = gm.row(4, 3.0, closed=False)
    for j in range(3):
        gm.wale(row[2 + j], short[j])  # short[3] has no parent
    top = gm.row(10, 4.0, closed=True)
    for i in range(2):
        gm.wale(row[i], top[i])
    for j in range(4):
        gm.wale(short[j], top[2 + j])
    for i in range(5, 9):
        gm.wale(row[i], top[i + 1])
    return gm.graph()


def crotch_short_row() -> KnitGraph:
    """A two-node short row whose nodes sit on opposite sides of the tube (where a split's
    crotch is), then a course in the round over all of it."""
    gm = GraphMaker()
    below = _tube_rows(gm, 12, 2)[-1]
    short = gm.row(2, 2.0, closed=False)
    gm.wale(below[8], short[0])
    gm.wale(below[2], short[1])
    top = gm.row(12, 3.0, closed=True)
    for i in range(12):
        gm.wale(short[0] if i == 8 else short[1] if i == 2 else below[i], top[i])
    return gm.graph()


def crossing_short_row() -> KnitGraph:
    """A short row whose first node comes from the increase at parent 3 while its second comes
    from parent 2: the two wales cross (as s2 traced the sock's heel)."""
    gm = GraphMaker()
    below = _tube_rows(gm, 10, 2)[-1]
    short = gm.row(5, 2.0, closed=False)
    gm.wale(below[3], short[0])
    gm.wale(below[2], short[1])
    gm.wale(below[3], short[2])
    gm.wale(below[4], short[3])
    gm.wale(below[5], short[4])
    top = gm.row(11, 3.0, closed=True)
    for i in range(2):
        gm.wale(below[i], top[i])
    for j in range(5):
        gm.wale(short[j], top[2 + j])
    for i in range(6, 10):
        gm.wale(below[i], top[i + 1])
    return gm.graph()


@pytest.mark.parametrize("make", [lone_node_taken_in, made_in_the_row, crotch_short_row,
                                  crossing_short_row])
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_planner_structures(make, finish):
    g = make()
    proved(g, finish=finish)
    proved(g, MachineProfile(rack_limit=2, sliders=False), finish=finish)


def test_parentless_nodes_are_tucked_on_empty_needles():
    g = made_in_the_row()
    result, _ = proved(g)
    bare = [v for v in range(g.n) if (g.col_in[v] < 0).all()]
    ins = result.program.instructions
    for v in bare:
        first = ins[result.node_ops[v][0]]
        assert first.op == "tuck", (v, first)


# The re-planned bunny graph (issue 11, items 1 and 3) has a 5-stitch short row whose last
# stitch sits on a loop 12 needles from the others; the scheduler brings that loop next to the
# row by transfers (``planner.schedule.gaps``) instead of floating 22-24 needles inside it.
PLANNED = ["cactus-p040", "cactus-p045", "cactus-p050", "sock-p035", "bunny-tips"]


@pytest.mark.parametrize("name", PLANNED)
def test_planned_graphs(name):
    g = read_knitgraph(DATA / f"schedule-{name}.txt")
    result, _ = proved(g)
    assert result.max_rack <= 4


@pytest.mark.parametrize("name", PLANNED)
def test_planned_graphs_float_no_longer_than_the_limit(name):
    result = schedule_knitgraph(read_knitgraph(DATA / f"schedule-{name}.txt"), MachineProfile())
    # a row that starts far from the yarn gets a new yarn instead of a long float, and a
    # short row's stitches far apart are brought together
    assert result.max_float <= MAX_FLOAT


def far_short_row(around: int = 40, start: int = 0, length: int = 6) -> KnitGraph:
    """A tube whose short rows sit half way round from where the course in the round ends
    (the yarn comes in at the back's right end, away from the hook, and ends its rounds at the
    front's right end; nodes 0.. are the front's left end)."""
    gm = GraphMaker()
    below = _tube_rows(gm, around, 2)[-1]
    top = list(below)
    for k in range(2):
        short = gm.row(length, 2.0 + k, closed=False)
        for j, v in enumerate(short):
            gm.wale(top[start + j], v)
            top[start + j] = v
    row = gm.row(around, 4.0, closed=True)
    gm.connect(top, row)
    return gm.graph()


def test_far_short_row_gets_a_new_yarn_not_a_float():
    g = far_short_row()
    result, _ = proved(g)
    assert result.max_float <= MAX_FLOAT
    assert result.yarns == 2
    text = "\n".join(c for cs in result.program.comments.values() for c in cs)
    assert "needles from the yarn: new yarn" in text


def row_steps(result: ScheduleResult, row: list[int]) -> list[int]:
    """Needles the yarn goes from one node of ``row`` to the next in its first course."""
    ins = result.program.instructions
    needles = [ins[op].needle for op in sorted(result.node_ops[v][0] for v in row)]
    return [abs(b.index - a.index) for a, b in zip(needles, needles[1:], strict=False)]


@pytest.mark.parametrize("args", [(16, 2, 2, 2), (20, 1, 3, 4), (12, 1, 2, 1)])
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_short_row_bridging_two_branch_tubes(args, finish):
    """Two tubes split from one, a short row over the end of one and the start of the other:
    the two cycles merge where the row joins them, so the row is knit as one run of
    neighbouring needles (no float across the gap between the tubes)."""
    g = gen.bridge(*args)
    short = next(r for r in g.rows() if g.row_in[r[0]] < 0)
    assert len(short) == 2 * args[3]
    result, _ = proved(g, finish=finish)
    # neighbours on one bed are 2 apart at half gauge; round a tube's edge at most 3
    assert max(row_steps(result, short)) <= 3, row_steps(result, short)
    proved(g, MachineProfile(rack_limit=2, sliders=False), finish=finish)


@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_short_row_on_a_lone_cast_on_node(finish):
    """A short row whose middle node is knit on a lone node cast on by itself (the bunny's
    row 0 with --end-tips): the lone loop joins the row between its neighbours."""
    g = gen.lone_start(12, 2, 5)
    short = next(r for r in g.rows() if len(r) == 5)
    result, _ = proved(g, finish=finish)
    assert max(row_steps(result, short)) <= 3, row_steps(result, short)
    proved(g, MachineProfile(rack_limit=2, sliders=False), finish=finish)


def short_row_over_tubes(tubes: int, around: int = 6, take: int = 2) -> KnitGraph:
    """``tubes`` tubes cast on side by side, a short row over ``take`` loops of each (the end of
    the first, the start of the others), then a course in the round on each tube."""
    gm = GraphMaker()
    rings = [gm.row(around, 0.0, closed=True) for _ in range(tubes)]
    short = gm.row(tubes * take, 1.0, closed=False)
    for i, ring in enumerate(rings):
        under = ring[around - take:] if i == 0 else ring[:take]
        for u, v in zip(under, short[i * take:(i + 1) * take], strict=True):
            gm.wale(u, v)
    for i, ring in enumerate(rings):
        mine = short[i * take:(i + 1) * take]
        below = ring[:around - take] + mine if i == 0 else mine + ring[take:]
        gm.connect(below, gm.row(around, 2.0, closed=True))
    return gm.graph()


@pytest.mark.parametrize("tubes", [2, 3])
def test_short_row_over_several_cast_on_tubes(tubes):
    proved(short_row_over_tubes(tubes))
    proved(short_row_over_tubes(tubes), MachineProfile(rack_limit=2, sliders=False))


def test_short_row_over_four_tubes_is_refused():
    """A short row over four tubes that all go on: refused with what to change."""
    g = short_row_over_tubes(4)
    with pytest.raises(ScheduleError, match=r"knit-graph row \d+: a short row takes loops "
                       "from 4 tubes.*split it into one short row per tube"):
        schedule_knitgraph(g, MachineProfile())
