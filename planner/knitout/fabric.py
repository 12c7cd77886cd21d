"""The fabric a knitout program makes: every loop, what it was pulled through, what was dropped.

``VirtualBed`` (``planner.knitout.bed``) appends to a ``Fabric`` as it executes a program; tests
and the scheduler's fidelity proof read it back to rebuild the fabric and compare it with a knit
graph. Conventions:

* Loop ids are 0, 1, 2 … in the order the loops were formed.
* ``Loop.parents`` are the loops the new loop was pulled through (the loops that stood on the
  needle when it knit or split); a tuck has no parents (it is laid on the needle, not pulled
  through), nor has a loop knit on an empty needle. A loop is *held* by its children: a loop
  with no child at the end of a program was dropped (``Fabric.drops``) or is still live.
* ``Loop.op_index`` is the 0-based index of the forming instruction among those executed,
  ``Loop.line`` its knitout line (0 if unknown), ``Loop.pass_index`` the 0-based carriage pass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from planner.knitout.program import Needle


@dataclass(frozen=True)
class Loop:
    """One loop of yarn formed by a knit, tuck or split."""

    id: int
    needle: Needle
    carriers: tuple[str, ...]
    kind: str  # "knit", "tuck" or "split"
    parents: tuple[int, ...]
    op_index: int
    line: int
    pass_index: int


@dataclass(frozen=True)
class Drop:
    """Loops released from a needle by a drop (or a knit with no carriers)."""

    needle: Needle
    loops: tuple[int, ...]
    op_index: int
    line: int


@dataclass
class Fabric:
    """Everything a program made: loops in forming order, drops, and summary figures."""

    loops: list[Loop] = field(default_factory=list)
    drops: list[Drop] = field(default_factory=list)
    passes: int = 0
    transfers: int = 0
    max_abs_rack: float = 0.0

    def children(self) -> dict[int, list[int]]:
        """loop id -> ids of the loops pulled through it (forming order)."""
        out: dict[int, list[int]] = {}
        for loop in self.loops:
            for p in loop.parents:
                out.setdefault(p, []).append(loop.id)
        return out

    def by_op_index(self) -> dict[int, Loop]:
        """instruction index -> the loop it formed (each instruction forms at most one)."""
        return {loop.op_index: loop for loop in self.loops}

    def dropped(self) -> set[int]:
        return {i for d in self.drops for i in d.loops}
