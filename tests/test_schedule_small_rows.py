"""Lone short rows (issue 11, item 5): a row of one to three stitches is never knit on a yarn of
its own; it goes just before its child row, on the yarn that knits that row."""

from __future__ import annotations

import pytest
from material import DATA
from test_schedule_planned import proved

from planner.knitgraph import read_knitgraph
from planner.knitout.program import Program
from planner.schedule import generators as gen
from planner.schedule.builder import NODE_TAG
from planner.schedule.rows import SMALL_ROW, row_infos, yarn_order


def yarn_pieces(program: Program) -> list[set[int]]:
    """The knit-graph nodes each yarn (inhook .. outhook) knits."""
    pieces: list[set[int]] = []
    current: set[int] | None = None
    for ins in program.instructions:
        if ins.op == "inhook":
            current = set()
        elif ins.op == "outhook" and current is not None:
            pieces.append(current)
            current = None
        elif current is not None and ins.comment:
            m = NODE_TAG.search(ins.comment)
            if m:
                current.add(int(m.group(1)))
    return pieces


def test_a_lone_cast_on_node_is_knit_by_the_yarn_of_its_row():
    # before issue 11 the lone node had a yarn of its own: inhook, tuck, knit, outhook
    g = gen.lone_start(12, 3, 5)
    result, _ = proved(g)
    assert all(len(p) > SMALL_ROW for p in yarn_pieces(result.program))
    infos, _ = row_infos(g)
    order = yarn_order(infos, g)
    lone = next(r for r, info in enumerate(infos) if len(info.nodes) == 1)
    k = next(i for i, step in enumerate(order) if step.row == lone)
    # knit right before its child row, which the same yarn goes on into
    assert order[k + 1].row in infos[lone].children and not order[k + 1].new_yarn


@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_planned_cactus_has_no_yarn_for_one_stitch(finish):
    # schedule-cactus-p050 starts a wale with one node cast on by itself (row 3)
    g = read_knitgraph(DATA / "schedule-cactus-p050.txt")
    result, _ = proved(g, finish=finish)
    main = [p for p in yarn_pieces(result.program) if p]  # the waste yarn knits no node
    assert main and all(len(p) > SMALL_ROW for p in main), [len(p) for p in main]


def test_small_rows_go_right_before_a_child_row_in_every_order():
    cases = dict(gen.SAMPLES)
    cases["heel with a 2-stitch top"] = lambda: gen.heel(16, 3, [8, 6, 4, 2], 3)
    seen = 0
    for name, make in cases.items():
        g = make()
        infos, _ = row_infos(g)
        order = yarn_order(infos, g)
        assert sorted(s.row for s in order) == list(range(len(infos))), name
        pos = {s.row: i for i, s in enumerate(order)}
        for r, info in enumerate(infos):
            assert all(pos[p] < pos[r] for p in info.parents), name
            if not info.closed and len(info.nodes) <= SMALL_ROW and info.children:
                nxt = order[pos[r] + 1]
                assert not nxt.new_yarn, (name, r)
                seen += 1
    assert seen >= 2  # the lone node and the heel's top


def test_a_heel_topped_by_two_stitches_is_knit_on_one_yarn():
    result, _ = proved(gen.heel(16, 3, [8, 6, 4, 2], 3))
    assert result.yarns == 1


@pytest.mark.slow
def test_planned_bunny_short_rows_beside_each_other_share_yarns():
    # schedule-bunny-tips: four short rows (6, 46, 3 and 2 nodes) on one course before the next
    # round; before issue 11 the 3- and 2-stitch rows and a lone cast-on node each had a yarn
    g = read_knitgraph(DATA / "schedule-bunny-tips.txt")
    result, _ = proved(g)
    pieces = [p for p in yarn_pieces(result.program) if p]  # bind-off yarns knit no node
    assert all(len(p) > SMALL_ROW for p in pieces), sorted(len(p) for p in pieces)[:5]
