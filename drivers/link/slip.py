"""SLIP byte-stuffing (RFC 1055) with an END byte before and after every frame.

SLIP is byte-local: a corrupted data byte stays one corrupted byte after unstuffing (COBS would
spread it over the rest of the block), which is what lets forward error correction repair it.
"""

from __future__ import annotations

import re

END = 0xC0
ESC = 0xDB
ESC_END = 0xDC
ESC_ESC = 0xDD


class SlipError(ValueError):
    """An ESC byte followed by something other than ESC_END / ESC_ESC."""


_END_B, _ESC_B = bytes((END,)), bytes((ESC,))
_ESC_PAIR, _END_PAIR = bytes((ESC, ESC_ESC)), bytes((ESC, ESC_END))
_BAD_ESCAPE = re.compile(rb"\xdb(?![\xdc\xdd])")


def slip_encode(body: bytes) -> bytes:
    """``END + stuffed(body) + END``."""
    # ESC first, so the ESC bytes introduced for END are not escaped again
    return _END_B + body.replace(_ESC_B, _ESC_PAIR).replace(_END_B, _END_PAIR) + _END_B


def slip_decode(stuffed: bytes | bytearray | memoryview, tolerant: bool = False) -> bytes:
    """Unstuff the bytes between two END bytes; raises ``SlipError`` on a bad escape unless
    ``tolerant`` (then ESC and the byte after it are kept as they are)."""
    data = bytes(stuffed)
    if ESC not in data:
        return data
    if not _BAD_ESCAPE.search(data):
        # in a valid stream every ESC starts a pair (a pair's second byte is never ESC), so
        # replacing pairs is exact
        return data.replace(_END_PAIR, _END_B).replace(_ESC_PAIR, _ESC_B)
    out = bytearray()
    it = iter(data)
    for byte in it:
        if byte != ESC:
            out.append(byte)
            continue
        nxt = next(it, None)
        if nxt == ESC_END:
            out.append(END)
        elif nxt == ESC_ESC:
            out.append(ESC)
        elif tolerant:
            # a byte damaged into ESC: keep both bytes so later bytes keep their positions
            # and the forward error correction can repair the damaged one
            out.append(ESC)
            if nxt is not None:
                out.append(nxt)
        else:
            raise SlipError("ESC not followed by ESC_END or ESC_ESC")
    return bytes(out)
