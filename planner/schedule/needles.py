"""Half-gauge needle layout: logical needles of the two beds and their knitout needles.

Convention (AutoKnit's): front logical needle ``p`` is ``f(2p)``, back logical needle ``q`` is
``b(2q + 1)``. So at racking 0 every hook facing a loop is empty: a front loop on ``f(2p)``
faces the free ``b(2p)``, a back loop on ``b(2q+1)`` faces the free ``f(2q+1)``. The scheduler
uses those free hooks to park the second loop of an increase (a split at racking 0) and, when
the profile has no sliders, to hold loops during a transfer. A loop's *home* (bed, logical)
follows from the parity of its needle, so a parked loop is still known as a front or back loop.
"""

from __future__ import annotations

from planner.knitout.program import Needle

Home = tuple[str, int]  # ("f" | "b", logical index)


def needle_of(bed: str, logical: int) -> Needle:
    return Needle("f", 2 * logical) if bed == "f" else Needle("b", 2 * logical + 1)


def home_of(needle: Needle) -> Home:
    """(bed, logical) of the loop on a hook; parked loops map to their home bed."""
    i = needle.index
    if needle.bed == "f":
        return ("f", i // 2) if i % 2 == 0 else ("b", (i - 1) // 2)
    if needle.bed == "b":
        return ("b", (i - 1) // 2) if i % 2 else ("f", i // 2)
    raise ValueError(f"no home for slider {needle}")


def park_of(needle: Needle) -> Needle:
    """The free hook facing ``needle`` at racking 0 (where a split sends the old loop)."""
    return Needle("b" if needle.bed == "f" else "f", needle.index)
