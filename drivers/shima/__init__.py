"""Shima Seiki SWG ``.dat`` codec: knitout ``Program`` ↔ the machine's raster file.

The format facts are in ``../shared/docs/dat-format.md``; the modules follow its sections:

* ``codes``      colour indices and option values (racking, carriers, speed, stitch table)
* ``passes``     ``Pass``: one carriage pass = one ``.dat`` row (kinds, slots, option values)
* ``formation``  ``form_passes``: knitout → passes, with every refusal (``DatEncodeError``)
* ``layout``     passes ↔ the raster (option columns, fixed rows, width line, position code)
* ``container``  the raster ↔ bytes (header, palette, run-length rows; ``DatFormatError``)
* ``decode``     raster rows → passes → knitout instructions
* ``dump``       a readable listing of a file's rows
* ``compare``    per-needle / per-carrier operation sequences (what a round trip keeps)

Public API::

    encode_dat(program, profile=None, *, source=None, warnings=None) -> bytes
    decode_dat(data, profile=None) -> Program
    dump_dat(data) -> str
    form_passes(program, profile=None, *, source=None, warnings=None) -> Formation
    read_passes(data, profile=None) -> tuple[Frame, list[Pass]]

Formation rules, kickbacks, carriage moves and the carrier/hook rows are described in
``formation``; what each row kind looks like in ``passes``; the raster coordinates in ``layout``.

``decode_dat`` returns instructions whose ``line`` is the ``.dat`` row they came from (row 0 is
the bottom row; pass k is row 7 + k), with ``Position: Keep`` and needle numbers placed where
the position code puts the design (``decode`` module docstring). ``encode_dat(decode_dat(d))``
gives ``d`` back byte for byte for every file ``encode_dat`` writes. Refusals name the knitout
line (``DatEncodeError``, a ``KnitoutError``); unreadable files name the byte offset or row
(``DatFormatError``, an ``InputError``).
"""

from __future__ import annotations

from drivers.shima.container import decode_container, encode_container
from drivers.shima.decode import passes_to_program, rows_to_passes
from drivers.shima.dump import dump_dat
from drivers.shima.errors import DatEncodeError, DatFormatError
from drivers.shima.formation import Formation, form_passes
from drivers.shima.layout import Frame, draw, read
from drivers.shima.passes import Pass
from planner.knitout.program import Program, bulk_records
from planner.profile import MachineProfile


def encode_dat(program: Program, profile: MachineProfile | None = None, *,
               source: str | None = None, warnings: list[str] | None = None) -> bytes:
    """The ``.dat`` file of ``program`` for ``profile`` (default SWG091N2)."""
    formation = form_passes(program, profile, source=source, warnings=warnings)
    return encode_container(draw(formation))


def read_passes(data: bytes, profile: MachineProfile | None = None
                ) -> tuple[Frame, list[Pass]]:
    """The frame and the pass rows of a ``.dat`` file (checked, not yet knitout)."""
    frame = read(decode_container(data))
    return frame, rows_to_passes(frame, profile)


def decode_dat(data: bytes, profile: MachineProfile | None = None) -> Program:
    """The knitout program of a ``.dat`` file (see the module docstring for lines/needles)."""
    frame, passes = read_passes(data, profile)
    with bulk_records():
        return passes_to_program(passes, frame.position, profile,
                                 pause_at_end=frame.pause_at_end)


__all__ = [
    "DatEncodeError",
    "DatFormatError",
    "Formation",
    "Frame",
    "Pass",
    "decode_dat",
    "dump_dat",
    "encode_dat",
    "form_passes",
    "read_passes",
]
