"""The carriage-pass record shared by the encoder and the decoder: one pass is one ``.dat`` row.

Slots are needle columns in front-bed coordinates: front needle ``f n`` (and slider ``fs n``)
sits in slot ``n``; back needle ``b n`` (and ``bs n``) in slot ``n + floor(R)`` at the pass's
racking ``R`` (dat-format.md §2.5). ``slots[i]`` / ``colours[i]`` are the pixels of the row in
the order the operations were added; a quarter-pitch slot holding a front and a back operation
is one pixel with a pair colour.

Kinds (what the row does):

* ``yarn``  knit / tuck / miss with carriers (directed; colours 51 52 11 12 216 217 3 41 42 88)
* ``split`` split with carriers (directed; 101 102; L12 = 10)
* ``drop``  knit without carriers (51 52 3; R3 = 255; direction from the carriage side)
* ``amiss`` tuck without carriers (11 12 88; L12 = 20; R3 = 0)
* ``xfer``  transfers (20 30; no direction; R5 = 1 knit cancel; L13 slider mode)
* ``move``  a row the encoder adds with no knitout operation of its own: a kickback, a
  carrier-out, a hook-release or an empty carriage move (colour 16 at one slot)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from drivers.shima import codes

YARN, SPLIT, DROP, AMISS, XFER, MOVE = "yarn", "split", "drop", "amiss", "xfer", "move"
KINDS = (YARN, SPLIT, DROP, AMISS, XFER, MOVE)


@dataclass
class Pass:
    """One carriage pass with everything its ``.dat`` row records.

    ``stitch`` is R6 (the transfer stitch on ``xfer`` rows), ``gripper`` R10, ``hook`` R15,
    ``slider`` L13, ``carriage_move`` R5 = 2, ``presser`` R11 = 101, ``pause`` L7 = 20.
    ``line`` is the knitout line that opened the pass (the .dat row number after decoding).
    """

    kind: str
    direction: str | None
    racking: float
    carriers: tuple[str, ...] = ()
    stitch: int = 0
    speed: int = 0
    slots: list[int] = field(default_factory=list)
    colours: list[int] = field(default_factory=list)
    presser: bool = False
    gripper: int = 0
    hook: int = 0
    slider: int = 0
    carriage_move: bool = False
    pause: bool = False
    line: int = 0

    @property
    def carrier_code(self) -> int:
        """R3: the carrier code, 255 on rows that move the carriage without yarn, 0 on
        transfer and a-miss rows."""
        if self.kind in (XFER, AMISS):
            return 0
        if not self.carriers:
            return codes.NO_CARRIER
        return codes.carrier_code(self.carriers)

    def options(self) -> tuple[dict[int, int], dict[int, int]]:
        """(left, right) option values of the row, by option number; zeros left out."""
        pitches, quarter, side = codes.racking_code(self.racking)
        speed = codes.speed_code(self.speed)
        left = {2: pitches, 3: quarter, 4: side, 5: speed, 6: speed}
        right = {3: self.carrier_code, 6: self.stitch, 9: codes.IGNORE_LINKS,
                 10: self.gripper, 11: codes.PRESSER_ON if self.presser else 0, 15: self.hook}
        if self.pause:
            left[7] = codes.PAUSE
        if self.kind == SPLIT:
            left[12] = codes.SPLIT_ROW
        elif self.kind == AMISS:
            left[12] = codes.AMISS_ROW
        if self.kind == XFER:
            left[13] = self.slider
            right[5] = codes.KNIT_CANCEL
            right[13] = codes.XFER_STITCH_APPLIES if self.stitch else 0
        elif self.carriage_move:
            right[5] = codes.CARRIAGE_MOVE
        return ({k: v for k, v in left.items() if v},
                {k: v for k, v in right.items() if v})
