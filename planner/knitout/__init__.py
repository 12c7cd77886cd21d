"""The one model of a knitting program: instruction records, knitout reader and writer.

``program`` defines the records (``Needle``, ``Instruction``, ``Program``), ``reader`` parses
knitout text into them (keeping line numbers), ``writer`` prints them back. The scheduler
produces these records, the ``.dat`` codec in ``drivers`` encodes and decodes them, and the
simulator executes them on the virtual bed; none of those keep a model of their own.

Bulk producers (readers, decoders) build records with ``new_instruction`` (positional, no
frozen ``__init__``) inside ``bulk_records()`` (the cyclic GC paused): a 600k-line program
reads in about a third of the time.
"""

from planner.knitout.program import (
    BEDS,
    OPCODES,
    Instruction,
    Needle,
    Program,
    bulk_records,
    new_instruction,
)
from planner.knitout.reader import parse_knitout, read_knitout
from planner.knitout.writer import format_instruction, knitout_text, write_knitout

__all__ = [
    "BEDS",
    "OPCODES",
    "Instruction",
    "Needle",
    "Program",
    "bulk_records",
    "format_instruction",
    "knitout_text",
    "new_instruction",
    "parse_knitout",
    "read_knitout",
    "write_knitout",
]
