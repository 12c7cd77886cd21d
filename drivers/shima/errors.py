"""Errors of the ``.dat`` codec.

``DatEncodeError`` is a knitout program the encoder refuses (it names the knitout line, like
every ``KnitoutError``); ``DatFormatError`` is a ``.dat`` file the decoder cannot read (it names
the byte offset or the raster row).
"""

from __future__ import annotations

from planner.errors import InputError, KnitoutError


class DatEncodeError(KnitoutError):
    """A knitout program the SWG ``.dat`` cannot express (or would express wrongly)."""


class DatFormatError(InputError):
    """A ``.dat`` file that is truncated, malformed or holds values this codec does not know.

    ``offset`` is the byte offset of the problem and ``row`` the raster row (0 = bottom row),
    whichever is known; the message starts with the file (``path``, or ".dat") and them.
    """

    def __init__(self, message: str, *, offset: int | None = None, row: int | None = None,
                 path: str | None = None):
        self.offset = offset
        self.row = row
        self.path = path
        self.reason = message
        where = [path or ".dat"]
        if offset is not None:
            where.append(f"byte {offset} (0x{offset:x})")
        if row is not None:
            where.append(f"row {row}")
        super().__init__(f"{', '.join(where)}: {message}")
