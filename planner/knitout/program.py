"""Records of a knitout program (knitout spec v0.6 semantics, ``;!knitout-2`` files).

Conventions (stated once, used by every layer):

* A ``Needle`` is a bed and an integer index. Beds: ``f`` front, ``b`` back (hooks) and ``fs``,
  ``bs`` (front / back sliders). Indices may be negative (knitout allows it; a machine profile
  decides what is on the machine).
* Direction ``+`` is increasing needle index (rightward), ``-`` decreasing.
* Racking ``R``: back needle ``b n`` is aligned with front needle ``f (n + R)``; positive R moves
  the back bed to the right. Transfers need an integer R.
* Carrier names are strings (``"1"`` … ``"10"`` on the SWG); order within a set matters.
* ``Instruction.line`` is the 1-based line in the source text (0 for records made in code), so
  every later error can name the knitout line.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

BEDS = ("f", "b", "fs", "bs")

#: opcode -> parameter shape. D direction, N needle, N2 second needle, CS carrier set,
#: R racking, LT stitch pair, V one value (number or word).
OPCODES: dict[str, str] = {
    "in": "CS",
    "inhook": "CS",
    "releasehook": "CS",
    "out": "CS",
    "outhook": "CS",
    "stitch": "LT",
    "rack": "R",
    "knit": "D N CS",
    "tuck": "D N CS",
    "split": "D N N2 CS",
    "miss": "D N CS",
    "drop": "N",
    "amiss": "N",
    "xfer": "N N2",
    "pause": "",
    "x-stitch-number": "V",
    "x-speed-number": "V",
    "x-presser-mode": "V",
    "x-sub-roller-number": "V",
    "x-xfer-stitch-number": "V",
}

#: Operations that form or move loops at a needle (everything else changes machine state).
NEEDLE_OPS = frozenset({"knit", "tuck", "split", "miss", "drop", "amiss", "xfer"})
CARRIER_OPS = frozenset({"in", "inhook", "releasehook", "out", "outhook"})


#: Largest |needle number| a program may name: far past any bed, far below float overflow.
MAX_NEEDLE_INDEX = 1_000_000


@dataclass(frozen=True, order=True, slots=True)
class Needle:
    """One needle (or slider) of a V-bed: ``Needle("f", 12)`` prints as ``f12``."""

    bed: str
    index: int

    def __post_init__(self) -> None:
        if self.bed not in BEDS:
            raise ValueError(f"unknown bed {self.bed!r}; expected one of {', '.join(BEDS)}")

    @property
    def is_front(self) -> bool:
        return self.bed in ("f", "fs")

    @property
    def is_slider(self) -> bool:
        return self.bed in ("fs", "bs")

    def opposite_bed(self) -> str:
        """The bed a transfer from this needle lands on (sliders transfer to hooks and back)."""
        return {"f": "b", "b": "f", "fs": "b", "bs": "f"}[self.bed]

    def __str__(self) -> str:
        return f"{self.bed}{self.index}"

    @classmethod
    def parse(cls, token: str) -> Needle:
        """Parse ``f12``, ``bs-3`` …; raises ``ValueError`` with the bad token."""
        for bed in ("fs", "bs", "f", "b"):
            if token.startswith(bed):
                rest = token[len(bed):]
                try:
                    index = int(rest)
                except ValueError:
                    break
                if abs(index) > MAX_NEEDLE_INDEX:  # later float arithmetic would overflow
                    raise ValueError(f"needle {token[:24]!r}{'…' if len(token) > 24 else ''}: "
                                     f"index beyond ±{MAX_NEEDLE_INDEX} (no bed is that wide)")
                return cls(bed, index)
        raise ValueError(
            f"bad needle {token!r}: expected a bed (f, b, fs, bs) followed by an integer, e.g. f12"
        )


@dataclass(frozen=True, slots=True)
class Instruction:
    """One knitout operation.

    ``needle``/``needle2`` are set for needle operations (``needle2`` for split/xfer targets),
    ``direction`` for knit/tuck/split/miss, ``carriers`` for carrier sets, ``value`` for rack
    (float), x-stitch-number / x-speed-number (int) and x-presser-mode (str), ``values`` for
    ``stitch L T``. ``comment`` is the text after ``;`` on that line, without the ``;``.
    """

    op: str
    direction: str | None = None
    needle: Needle | None = None
    needle2: Needle | None = None
    carriers: tuple[str, ...] = ()
    value: float | int | str | None = None
    values: tuple[float, ...] = ()
    line: int = 0
    comment: str = ""

    @property
    def is_needle_op(self) -> bool:
        return self.op in NEEDLE_OPS

    @property
    def is_transfer(self) -> bool:
        """A loop move with no yarn: ``xfer`` or a carrier-less ``split``."""
        return self.op == "xfer" or (self.op == "split" and not self.carriers)

    def normalised(self) -> Instruction:
        """The spec's synonyms spelled out: drop = knit +, amiss = tuck +, xfer = split +."""
        if self.op == "drop":
            return Instruction("knit", "+", self.needle, line=self.line, comment=self.comment)
        if self.op == "amiss":
            return Instruction("tuck", "+", self.needle, line=self.line, comment=self.comment)
        if self.op == "xfer":
            return Instruction(
                "split", "+", self.needle, self.needle2, line=self.line, comment=self.comment
            )
        return self


class _Builder:
    """Same slot layout as ``Instruction`` but mutable: ``new_instruction`` fills one and then
    turns it into an ``Instruction`` (``__class__`` assignment between equal layouts)."""

    __slots__ = Instruction.__slots__

    def __init__(self, op, direction, needle, needle2, carriers, value, values, line, comment):
        self.op = op
        self.direction = direction
        self.needle = needle
        self.needle2 = needle2
        self.carriers = carriers
        self.value = value
        self.values = values
        self.line = line
        self.comment = comment


def new_instruction(op: str, direction: str | None, needle: Needle | None,
                    needle2: Needle | None, carriers: tuple[str, ...],
                    value: float | int | str | None, values: tuple[float, ...], line: int,
                    comment: str) -> Instruction:
    """``Instruction(...)`` with every field given positionally, built without the frozen
    ``__init__`` (about twice as fast: readers and decoders make hundreds of thousands)."""
    ins = _Builder(op, direction, needle, needle2, carriers, value, values, line, comment)
    ins.__class__ = Instruction
    return ins  # type: ignore[return-value]


@contextmanager
def bulk_records() -> Iterator[None]:
    """Pause the cyclic garbage collector while hundreds of thousands of (acyclic) records are
    made: its collections would rescan every record made so far. Restores the previous state."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


@dataclass
class Program:
    """A knitout program: version, ordered headers (``;;Name: value``), instructions.

    ``comments[i]`` holds the whole-line comments (without ``;``) that stand just before
    instruction ``i`` (``i == len(instructions)`` for comments at the end), so pass-to-row
    annotations survive a read/write round trip; instructions keep their trailing comments.
    ``header_lines`` maps a header name to its line in the source file and ``warnings`` holds
    what the reader accepted leniently (CRLF line ends, a newer version, unknown or repeated
    headers); neither takes part in comparing programs.
    """

    version: int = 2
    headers: dict[str, str] = field(default_factory=dict)
    instructions: list[Instruction] = field(default_factory=list)
    comments: dict[int, list[str]] = field(default_factory=dict)
    header_lines: dict[str, int] = field(default_factory=dict, compare=False)
    warnings: list[str] = field(default_factory=list, compare=False)

    @property
    def carriers(self) -> tuple[str, ...]:
        """Carrier names declared by the ``Carriers`` header (empty if there is none)."""
        return tuple(self.headers.get("Carriers", "").split())

    def append(self, instruction: Instruction) -> None:
        self.instructions.append(instruction)

    def comment(self, text: str) -> None:
        """Add a whole-line comment before the next instruction appended."""
        self.comments.setdefault(len(self.instructions), []).append(text)
