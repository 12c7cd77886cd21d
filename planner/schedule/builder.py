"""Writes the scheduler's knitout: headers, racking, yarn in/out, stitches tagged with nodes.

Every stitch that knits a knit-graph node carries the trailing comment ``n<node>/<course>``
(course 1 or 2, see ``planner.schedule``), so the fidelity proof can rebuild the fabric from
the program text alone. Knitting always happens at racking 0; transfers set their own racking.
"""

from __future__ import annotations

import re

from planner.knitout.program import Instruction, Needle, Program
from planner.profile import MachineProfile

NODE_TAG = re.compile(r"\bn(\d+)/([12])\b")


class Builder:
    """Appends instructions to a knitout 2 program and keeps the machine-side bookkeeping."""

    def __init__(self, profile: MachineProfile, *, main: str, waste: str | None):
        self.profile = profile
        headers = {
            "Machine": profile.model,
            "Gauge": str(profile.gauge),
            "Carriers": " ".join(profile.carriers),
            f"Yarn-{main}": "main",
        }
        if waste is not None:
            headers[f"Yarn-{waste}"] = "waste"
        headers["Position"] = "Keep"
        self.program = Program(version=2, headers=headers)
        self.racking = 0
        self.hooked: str | None = None
        self.pending: str | None = None
        self.hook_used = False
        self._hook_first: tuple[int, str] | None = None  # slot and direction of its 1st stitch
        self.transfers = 0
        self.max_rack = 0
        self.stitches = 0
        self._last_pos: dict[str, int] = {}  # needle index of each carrier's last stitch
        # needle holding each carrier's latest loop while it is still on a needle (the bed and
        # the peer measure a float from there, across outhook and inhook: one strand per carrier)
        self.held: dict[str, Needle] = {}
        # longest run of needles a yarn crossed without a stitch beyond the half-gauge step of
        # 2, between consecutive stitches of one carrier on either bed (pitches)
        self.max_float = 0
        self.append(Instruction("x-stitch-number", value=profile.stitch_number))
        self.append(Instruction("x-speed-number", value=profile.speed_number))

    def append(self, ins: Instruction) -> int:
        self.program.instructions.append(ins)
        return len(self.program.instructions) - 1

    def comment(self, text: str) -> None:
        self.program.comment(text)

    def rack(self, r: int) -> None:
        if r != self.racking:
            self.append(Instruction("rack", value=r))
            self.racking = r
            self.max_rack = max(self.max_rack, abs(r))

    # -- yarn --------------------------------------------------------------------------------
    def inhook(self, carrier: str) -> None:
        """Bring a yarn in with the hook; the ``inhook`` is written just before its first
        stitch, so transfers in between never happen with a yarn end on the hook."""
        self.pending = carrier
        self._last_pos.pop(carrier, None)

    def release(self) -> None:
        """Release the hook if it holds a yarn that has made a stitch."""
        if self.hooked is not None and self.hook_used:
            self.append(Instruction("releasehook", carriers=(self.hooked,)))
            self.hooked = None
            self._hook_first = None

    @property
    def away_from_hook(self) -> str:
        """The direction of a new yarn's first pass (away from the yarn inserting hook)."""
        return "-" if self.profile.hook_side == "right" else "+"

    def fresh(self, carrier: str) -> bool:
        """True while ``carrier`` waits for its ``inhook`` (its next stitch is its first)."""
        return self.pending == carrier

    def _release_before(self, direction: str, needle: Needle) -> None:
        """Release the hook as soon as the yarn's first pass ends: before a stitch that turns
        back, or one on the hook's side of the first stitch (the hook is there)."""
        if self.hooked is None or not self.hook_used or self._hook_first is None:
            return
        slot, first_dir = self._hook_first
        if direction != first_dir or (needle.index - slot) * self.profile.hook_sign > 0:
            self.release()

    def outhook(self, carrier: str) -> None:
        if self.pending == carrier:
            self.pending = None  # never stitched: nothing to take out
            return
        self.release()
        self.append(Instruction("outhook", carriers=(carrier,)))
        self._last_pos.pop(carrier, None)

    # -- stitches ----------------------------------------------------------------------------
    def _stitch(self, op: str, direction: str, needle: Needle, carrier: str, tag: str,
                needle2: Needle | None = None) -> int:
        self.rack(0)
        if self.pending == carrier and op != "miss" and direction != self.away_from_hook:
            # the carrier comes in from the hook's side, so a yarn's first loop is made moving
            # away from the hook; where the row runs the other way (a short row whose ends both
            # start toward the hook) the yarn turns at that first loop after the hook lets go
            direction = self.away_from_hook
        self._release_before(direction, needle)
        if self.pending == carrier:
            self.append(Instruction("inhook", carriers=(carrier,)))
            self.pending = None
            self.hooked = carrier
            self.hook_used = False
        if self.hooked == carrier and op != "miss" and not self.hook_used:
            self.hook_used = True
            self._hook_first = (needle.index, direction)
        if op != "miss":
            self._track(op, needle, needle2, carrier)
        pos = self._last_pos.get(carrier)
        if pos is not None:  # across the beds too: a float from f to b is as long (racking 0)
            self.max_float = max(self.max_float, abs(needle.index - pos) - 2)
        self._last_pos[carrier] = needle.index
        if op != "miss":
            self.stitches += 1
        return self.append(Instruction(op, direction, needle, needle2, carriers=(carrier,),
                                       comment=tag))

    def knit(self, direction: str, needle: Needle, carrier: str, tag: str = "") -> int:
        return self._stitch("knit", direction, needle, carrier, tag)

    def tuck(self, direction: str, needle: Needle, carrier: str, tag: str = "") -> int:
        return self._stitch("tuck", direction, needle, carrier, tag)

    def split(self, direction: str, needle: Needle, to: Needle, carrier: str, tag: str = ""
              ) -> int:
        return self._stitch("split", direction, needle, carrier, tag, needle2=to)

    def miss(self, direction: str, needle: Needle, carrier: str) -> int:
        return self._stitch("miss", direction, needle, carrier, "")

    def xfer(self, src: Needle, dst: Needle) -> None:
        self.release()  # never rack or transfer with a yarn end on the hook
        self.append(Instruction("xfer", needle=src, needle2=dst))
        self.transfers += 1
        self._move_held(src, dst)

    def drop(self, needle: Needle) -> None:
        self.append(Instruction("drop", needle=needle))
        self._move_held(needle, None)

    # -- where each carrier's latest loop is ---------------------------------------------------
    def _move_held(self, src: Needle, dst: Needle | None) -> None:
        for c, n in list(self.held.items()):
            if n == src:
                if dst is None:
                    del self.held[c]
                else:
                    self.held[c] = dst

    def _track(self, op: str, needle: Needle, needle2: Needle | None, carrier: str) -> None:
        if op == "knit":
            self._move_held(needle, None)  # the loops there are pulled through
        elif op == "split" and needle2 is not None:
            self._move_held(needle, needle2)
        self.held[carrier] = needle

    def float_from_held(self, carrier: str, needle: Needle) -> int:
        """Slots ``carrier``'s yarn would float from its latest loop still on a needle to a
        stitch on ``needle`` (0 if none is held); stitches are made at racking 0."""
        last = self.held.get(carrier)
        return 0 if last is None else abs(needle.index - last.index)

    def switch_pending(self, carrier: str) -> None:
        """Let a yarn waiting for its ``inhook`` come in on ``carrier`` instead."""
        assert self.pending is not None
        self.pending = carrier
        self.program.headers.setdefault(f"Yarn-{carrier}", "main")


def node_tag(node: int, course: int) -> str:
    return f"n{node}/{course}"
