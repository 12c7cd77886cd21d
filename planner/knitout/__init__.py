"""The one model of a knitting program: instruction records, knitout reader and writer.

``program`` defines the records (``Needle``, ``Instruction``, ``Program``), ``reader`` parses
knitout text into them (keeping line numbers), ``writer`` prints them back. The scheduler
produces these records, the ``.dat`` codec in ``drivers`` encodes and decodes them, and the
simulator executes them on the virtual bed; none of those keep a model of their own.
"""

from planner.knitout.program import (
    BEDS,
    OPCODES,
    Instruction,
    Needle,
    Program,
)
from planner.knitout.reader import parse_knitout, read_knitout
from planner.knitout.writer import format_instruction, knitout_text, write_knitout

__all__ = [
    "BEDS",
    "OPCODES",
    "Instruction",
    "Needle",
    "Program",
    "format_instruction",
    "knitout_text",
    "parse_knitout",
    "read_knitout",
    "write_knitout",
]
