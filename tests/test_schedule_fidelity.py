"""Fidelity proof: it accepts the scheduler's programs and catches each kind of wrong fabric."""

from __future__ import annotations

import dataclasses

import pytest

from planner.knitout.bed import BedError, instruction_lines
from planner.knitout.program import Instruction, Needle, Program
from planner.knitout.writer import knitout_text
from planner.profile import MachineProfile
from planner.schedule import FidelityError, schedule_knitgraph
from planner.schedule import generators as gen
from planner.schedule.fidelity import prove_fidelity

PROFILE = MachineProfile()


@pytest.fixture(scope="module")
def taper():
    g = gen.taper([12, 12, 10, 10])
    return g, schedule_knitgraph(g, PROFILE)


def edited(program: Program, index: int, ins: Instruction | None) -> Program:
    """A copy of the program with instruction ``index`` replaced (or removed if None)."""
    out = list(program.instructions)
    if ins is None:
        del out[index]
    else:
        out[index] = ins
    return Program(program.version, dict(program.headers), out, {})


def test_accepts_the_scheduled_program(taper):
    g, result = taper
    report = prove_fidelity(g, result.program, PROFILE)
    assert report.wale_links == len(g.wale_edges())


@pytest.mark.parametrize("node, course, tag, message", [
    (5, 2, "", "node 5 course 2 is never knit"),
    (6, 1, "n5/1", "node 5 course 1 is knit twice"),
    (6, 1, "n999/1", "tag n999/1 names no node"),
])
def test_wrong_node_tags(taper, node, course, tag, message):
    g, result = taper
    op = result.node_ops[node][course - 1]
    ins = result.program.instructions[op]
    prog = edited(result.program, op, dataclasses.replace(ins, comment=tag))
    with pytest.raises(FidelityError, match=message):
        prove_fidelity(g, prog, PROFILE)


def test_swapped_tags_break_the_course_links(taper):
    g, result = taper
    row = g.rows()[2]
    a, b = row[2], row[5]
    ins = result.program.instructions
    prog = Program(2, dict(result.program.headers), list(ins), {})
    for course in (0, 1):
        oa, ob = result.node_ops[a][course], result.node_ops[b][course]
        prog.instructions[oa] = dataclasses.replace(ins[oa], comment=ins[ob].comment)
        prog.instructions[ob] = dataclasses.replace(ins[ob], comment=ins[oa].comment)
    with pytest.raises(FidelityError, match="wale links|course link|not neighbours"):
        prove_fidelity(g, prog, PROFILE)


def test_a_missing_decrease_transfer(taper):
    g, result = taper
    dec = next(v for v in range(g.n) if (g.col_in[v] >= 0).sum() == 2)
    op = result.node_ops[dec][0]
    # the last transfer before the decrease's course is the one that completes a stack
    last_xfer = max(i for i, ins in enumerate(result.program.instructions[:op])
                    if ins.op == "xfer")
    prog = edited(result.program, last_xfer, None)
    with pytest.raises((FidelityError, BedError)):
        prove_fidelity(g, prog, PROFILE)


def test_unbound_top_unravels():
    g = gen.tube(6, 2)
    result = schedule_knitgraph(g, PROFILE)
    ins = result.program.instructions
    start = next(i for i, x in enumerate(ins) if x.op == "knit" and not x.comment
                 and i > max(result.node_ops[v][1] for v in range(g.n)))
    # replace the bind-off by: yarn out, then drop every needle of the top course
    tops = [ins[result.node_ops[v][1]].needle for v in g.rows()[-1]]
    body = ins[:start] + [Instruction("outhook", carriers=("1",))]
    body += [Instruction("drop", needle=n) for n in tops]
    prog = Program(2, dict(result.program.headers), body, {})
    with pytest.raises(FidelityError, match="is dropped: that stitch unravels"):
        prove_fidelity(g, prog, PROFILE)


def test_bed_errors_come_first_with_the_line(taper):
    g, result = taper
    op = result.node_ops[g.rows()[2][3]][0]
    ins = result.program.instructions[op]
    prog = edited(result.program, op, dataclasses.replace(ins, needle=Needle("fs", 10)))
    with pytest.raises(BedError, match=r"^\d+: knit: cannot knit on slider fs10") as info:
        prove_fidelity(g, prog, PROFILE)
    assert info.value.line == instruction_lines(prog)[op]
    assert " fs10 " in knitout_text(prog).splitlines()[info.value.line - 1]
