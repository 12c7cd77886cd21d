"""SLIP byte-stuffing (RFC 1055) with an END byte before and after every frame.

SLIP is byte-local: a corrupted data byte stays one corrupted byte after unstuffing (COBS would
spread it over the rest of the block), which is what lets forward error correction repair it.
"""

from __future__ import annotations

END = 0xC0
ESC = 0xDB
ESC_END = 0xDC
ESC_ESC = 0xDD

_ENCODE = {END: bytes((ESC, ESC_END)), ESC: bytes((ESC, ESC_ESC))}


class SlipError(ValueError):
    """An ESC byte followed by something other than ESC_END / ESC_ESC."""


def slip_encode(body: bytes) -> bytes:
    """``END + stuffed(body) + END``."""
    if END not in body and ESC not in body:
        return bytes((END,)) + body + bytes((END,))
    out = bytearray((END,))
    for byte in body:
        out += _ENCODE.get(byte, bytes((byte,)))
    out.append(END)
    return bytes(out)


def slip_decode(stuffed: bytes | bytearray | memoryview, tolerant: bool = False) -> bytes:
    """Unstuff the bytes between two END bytes; raises ``SlipError`` on a bad escape unless
    ``tolerant`` (then ESC and the byte after it are kept as they are)."""
    data = bytes(stuffed)
    if ESC not in data:
        return data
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
