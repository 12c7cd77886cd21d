"""Split a knitout ``Program`` into carriage passes, the unit the simulated machine works in.

The split is the virtual bed's own (``planner.knitout.bed.PassCounter``), so "pass n of N" here
is the bed's pass count. Non-needle operations (rack, in/out, stitch settings, pause) travel
with the pass that follows them; trailing ones form a last pass with no needle operations. A
*course* is a pass that lays yarn (knit, tuck, split or miss with carriers); courses are
numbered 1, 2, … in knitting order and progress is reported as course n of N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from planner.knitout.bed import PassCounter
from planner.knitout.program import Instruction, Program


@dataclass
class Pass:
    """Instructions of one carriage pass; ``course`` is its 1-based course number or 0."""

    instructions: list[Instruction] = field(default_factory=list)
    carriers: tuple[str, ...] = ()
    course: int = 0

    @property
    def line(self) -> int:
        """Knitout line of the first needle operation (or of the first instruction)."""
        for ins in self.instructions:
            if ins.is_needle_op:
                return ins.line
        return self.instructions[0].line if self.instructions else 0


def split_passes(program: Program) -> list[Pass]:
    """Group ``program.instructions`` into passes and number the courses."""
    counter = PassCounter()
    passes: list[Pass] = []
    pending: list[Instruction] = []
    for ins in program.instructions:
        if counter.feed(ins):
            passes.append(Pass(pending))
            pending = []
            if ins.carriers and ins.op in ("knit", "tuck", "split", "miss"):
                passes[-1].carriers = ins.carriers
        if passes and ins.is_needle_op:
            passes[-1].instructions += pending + [ins]  # state ops inside a pass stay in it
            pending = []
        else:
            pending.append(ins)
    if pending:
        passes.append(Pass(pending))
    course = 0
    for p in passes:
        if p.carriers:
            course += 1
            p.course = course
    return passes


def course_count(passes: list[Pass]) -> int:
    return sum(1 for p in passes if p.course)
