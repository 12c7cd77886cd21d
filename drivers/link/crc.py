"""The frame check: CRC-32/ISO-HDLC (the zlib / Ethernet CRC-32).

Parameters (Rocksoft model): width 32, poly 0x04C11DB7, init 0xFFFFFFFF, reflected in and out,
xorout 0xFFFFFFFF; check value ``crc32(b"123456789") == 0xCBF43926``. Stored big-endian after the
payload. zlib computes exactly this variant, so it is used rather than a table of our own.
"""

from __future__ import annotations

import zlib

CHECK_VALUE = 0xCBF43926


def crc32(data: bytes | bytearray | memoryview) -> int:
    """CRC-32/ISO-HDLC of ``data``."""
    return zlib.crc32(data) & 0xFFFFFFFF
