"""Faults of the shop floor, by course: what stops a real V-bed besides a bad program.

Each fires once, when the machine reaches its course (or, for yarn out, when the carrier has
used up its cone), and stops the job with its protocol code and the course:

* ``yarn_break_at`` C — the yarn breaks (0x0406); the operator ties it, the job resumes at C;
* ``jam_at`` C — the carriage jams (0x040A); START and RESUME are refused until an operator
  clears it (CLEAR, ``knit-station machine clear``);
* ``drop_stitch_at`` C — a loop falls off a needle (0x0405): the fabric keeps the loss, so
  resuming at C knits a ladder there (the next loop on that needle has no parent);
* ``yarn_out`` "K:L" — carrier K's cone is empty after L metres (0x040B), counting
  ``YARN_PER_LOOP_MM`` of yarn per loop it forms; a new cone, then resume at that course;
* ``door_open_at`` C — a safety door opens (0x040C).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from drivers.link.error_codes import ErrorCode
from simulators.passes import Pass

#: Yarn one loop takes, millimetres (an assumed figure for a 15-gauge stitch; it only sets
#: when ``yarn_out`` fires).
YARN_PER_LOOP_MM = 10.0


@dataclass(frozen=True)
class ShopFault:
    code: ErrorCode
    reason: str
    course: int
    drop_needle: bool = False  # a dropped stitch: the machine takes a loop off a needle


@dataclass
class ShopFaults:
    yarn_break_at: int | None = None
    jam_at: int | None = None
    drop_stitch_at: int | None = None
    door_open_at: int | None = None
    yarn_out_carrier: str | None = None
    yarn_out_metres: float | None = None
    used_mm: dict[str, float] = field(default_factory=dict)

    def before(self, p: Pass) -> ShopFault | None:
        """The fault that stops the machine before it knits pass ``p``, if any (one-shot)."""
        c = p.course
        if not c:
            return None
        where = f"at course {c} (line {p.line})"
        if c == self.yarn_break_at:
            self.yarn_break_at = None
            return ShopFault(ErrorCode.YARN_BREAK, f"yarn break on carrier "
                             f"{' '.join(p.carriers)} {where}", c)
        if c == self.jam_at:
            self.jam_at = None
            return ShopFault(ErrorCode.JAM, f"carriage jammed {where}; clear it at the machine "
                             "(knit-station machine clear), then resume", c)
        if c == self.drop_stitch_at:
            self.drop_stitch_at = None
            return ShopFault(ErrorCode.LOOP_DROPPED, f"dropped stitch detected {where}", c,
                             drop_needle=True)
        if c == self.door_open_at:
            self.door_open_at = None
            return ShopFault(ErrorCode.DOOR_OPEN, f"safety door opened {where}", c)
        return None

    def used(self, carriers: tuple[str, ...], loops: int, p: Pass) -> ShopFault | None:
        """Count the yarn of ``loops`` formed by ``carriers`` in pass ``p``; the yarn-out fault
        once carrier K has used its ``yarn_out_metres``."""
        k = self.yarn_out_carrier
        if k is None or self.yarn_out_metres is None or k not in carriers or not loops:
            return None
        self.used_mm[k] = self.used_mm.get(k, 0.0) + loops * YARN_PER_LOOP_MM
        if self.used_mm[k] < 1000 * self.yarn_out_metres:
            return None
        self.yarn_out_carrier = None
        course = (p.course or 0) + 1  # the pass was knitted; the next course lacks yarn
        return ShopFault(ErrorCode.YARN_OUT, f"carrier {k} ran out of yarn after "
                         f"{self.yarn_out_metres:g} m, before course {course}; put on a new "
                         f"cone, then resume at course {course}", course)


def parse_yarn_out(text: str) -> tuple[str, float]:
    """``"K:L"`` → (carrier K, L metres); ``ValueError`` with the reason otherwise."""
    carrier, sep, metres = text.partition(":")
    try:
        length = float(metres)
    except ValueError:
        length = -1.0
    if not sep or not carrier.strip() or not length > 0:
        raise ValueError(f"yarn_out {text!r}: expected CARRIER:METRES, e.g. 3:25")
    return carrier.strip(), length
