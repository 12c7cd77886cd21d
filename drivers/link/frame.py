"""Frame layout, encoder and a pure, garbage-proof decoder.

On the wire every frame is ``END stuffed(body) END`` (SLIP, see ``slip.py``). The body is::

    format u8 | kind u8 | flags u8 | epoch u8 | seq u16 | ack u16 | length u16 | payload | crc32

(big-endian). ``format`` is 0x4B for a plain body and 0xB4 for a body protected by Reed-Solomon
forward error correction (``fec.py``; the two values differ in all 8 bits, so the decoder picks
the nearer one). The CRC (``crc.py``) covers ``kind`` .. ``payload``. ``kind`` < 0x10 are link
control frames, the rest application messages; ``flags`` bit 0 (MORE) marks a fragment that the
next sequence number continues (long messages are cut into frames). ``seq`` numbers application
frames modulo 2**16, ``ack`` is the next sequence number the sender of the frame expects (a
cumulative acknowledgement carried by every frame).

``parse_frame`` looks at a receive buffer and says NEED_MORE, RESYNC (garbage up to the next END
skipped, with the reason) or FRAME; it never raises on any input. ``FrameDecoder`` keeps the
buffer and counts the errors.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass, field

from drivers.link import fec
from drivers.link.crc import crc32
from drivers.link.slip import END, SlipError, slip_decode, slip_encode

FORMAT_PLAIN = 0x4B
FORMAT_FEC = 0xB4
HEADER = struct.Struct(">BBBHHH")  # kind, flags, epoch, seq, ack, length
FLAG_MORE = 0x01
#: First fragment of a message (1.1): a receiver still holding fragments of an earlier
#: message (its sender lost the link mid-message) drops them instead of joining the two.
FLAG_FIRST = 0x02
CRC = struct.Struct(">I")
OVERHEAD = 1 + HEADER.size + CRC.size  # 14 bytes of body around the payload
MAX_PAYLOAD = 4096
SEQ_MOD = 1 << 16


class Status(enum.Enum):
    NEED_MORE = "need-more"
    RESYNC = "resync"
    FRAME = "frame"


class FrameErrorKind(enum.Enum):
    TRUNCATED = "truncated"  # fewer bytes than the header or the length field says
    BAD_LENGTH = "bad-length"  # more bytes than the length field says
    BAD_CRC = "bad-crc"
    BAD_ESCAPE = "bad-escape"  # SLIP ESC followed by a byte that is not ESC_END / ESC_ESC
    OVERSIZE = "oversize"  # no END within the largest possible frame
    FEC_FAILED = "fec-failed"  # more errors than the Reed-Solomon code can repair


@dataclass(frozen=True)
class Frame:
    kind: int
    seq: int = 0
    ack: int = 0
    payload: bytes = b""
    epoch: int = 0
    flags: int = 0
    fec: bool = False  # decoded: body was FEC-protected; encoding: protect it
    corrected: int = 0  # decoded: bytes repaired by FEC


@dataclass(frozen=True)
class Parsed:
    status: Status
    consumed: int  # bytes of the buffer the caller may drop
    frame: Frame | None = None
    error: FrameErrorKind | None = None


def max_stuffed(max_payload: int = MAX_PAYLOAD) -> int:
    """Longest stuffed body (between END bytes) a frame with ``max_payload`` can have."""
    return 2 * fec.encoded_size(OVERHEAD - 1 + max_payload) + 2


def encode_frame(frame: Frame) -> bytes:
    """The frame as wire bytes (END .. END)."""
    if not 0 <= frame.kind <= 0xFF:
        raise ValueError(f"frame kind {frame.kind} out of range 0..255")
    if len(frame.payload) > 0xFFFF:
        raise ValueError(f"payload of {len(frame.payload)} bytes exceeds 65535")
    inner = HEADER.pack(frame.kind, frame.flags & 0xFF, frame.epoch & 0xFF, frame.seq % SEQ_MOD,
                        frame.ack % SEQ_MOD, len(frame.payload)) + frame.payload
    inner += CRC.pack(crc32(inner))
    if frame.fec:
        return slip_encode(bytes((FORMAT_FEC,)) + fec.encode(inner))
    return slip_encode(bytes((FORMAT_PLAIN,)) + inner)


def _is_fec(fmt: int) -> bool:
    return bin(fmt ^ FORMAT_FEC).count("1") < bin(fmt ^ FORMAT_PLAIN).count("1")


def _announced_size(first: bytes) -> int | None:
    """Bytes of header + payload + CRC the header at the start of ``first`` announces."""
    if len(first) < HEADER.size:
        return None
    length = HEADER.unpack_from(first)[-1]
    return HEADER.size + length + CRC.size if length <= 0xFFFF else None


def decode_body(body: bytes) -> Frame | FrameErrorKind:
    """Check and split an unstuffed body; an error kind instead of an exception."""
    if len(body) < OVERHEAD:
        return FrameErrorKind.TRUNCATED
    corrected = 0
    use_fec = _is_fec(body[0])
    inner = body[1:]
    if use_fec:
        repaired = fec.decode_with_repair(inner, _announced_size)
        if repaired is None:
            return FrameErrorKind.FEC_FAILED
        inner, corrected, shifts = repaired
        corrected += shifts
        if len(inner) < OVERHEAD - 1:
            return FrameErrorKind.TRUNCATED
    kind, flags, epoch, seq, ack, length = HEADER.unpack_from(inner)
    present = len(inner) - HEADER.size - CRC.size
    if length > present:
        return FrameErrorKind.TRUNCATED
    if length < present:
        return FrameErrorKind.BAD_LENGTH
    (crc,) = CRC.unpack_from(inner, len(inner) - CRC.size)
    if crc != crc32(inner[:-CRC.size]):
        return FrameErrorKind.BAD_CRC
    payload = bytes(inner[HEADER.size:HEADER.size + length])
    return Frame(kind, seq, ack, payload, epoch, flags, use_fec, corrected)


def parse_frame(buf: bytes | bytearray, max_payload: int = MAX_PAYLOAD) -> Parsed:
    """Decode the first frame in ``buf`` (a receive buffer); never raises."""
    start = 0
    n = len(buf)
    while start < n and buf[start] == END:
        start += 1
    limit = max_stuffed(max_payload)
    stop = buf.find(END, start) if start < n else -1
    if stop < 0:
        if n - start > limit:
            return Parsed(Status.RESYNC, n, error=FrameErrorKind.OVERSIZE)
        return Parsed(Status.NEED_MORE, start)
    consumed = stop + 1
    if stop - start > limit:
        return Parsed(Status.RESYNC, consumed, error=FrameErrorKind.OVERSIZE)
    raw = buf[start:stop]
    try:
        body = slip_decode(raw)
    except SlipError:
        # a damaged FEC frame may still be repaired: unstuff keeping positions and let the
        # Reed-Solomon code decide; a plain frame with a bad escape is lost
        body = slip_decode(raw, tolerant=True)
        if not _is_fec(body[0]):
            return Parsed(Status.RESYNC, consumed, error=FrameErrorKind.BAD_ESCAPE)
    result = decode_body(body)
    if isinstance(result, FrameErrorKind):
        return Parsed(Status.RESYNC, consumed, error=result)
    return Parsed(Status.FRAME, consumed, frame=result)


@dataclass
class DecoderCounts:
    frames: int = 0
    errors: dict[FrameErrorKind, int] = field(default_factory=dict)
    corrected_bytes: int = 0

    @property
    def total_errors(self) -> int:
        return sum(self.errors.values())


class FrameDecoder:
    """Accumulates received bytes and yields frames and errors in arrival order."""

    def __init__(self, max_payload: int = MAX_PAYLOAD):
        self.max_payload = max_payload
        self._buf = bytearray()
        self.counts = DecoderCounts()

    def feed(self, data: bytes) -> list[Frame | FrameErrorKind]:
        self._buf += data
        out: list[Frame | FrameErrorKind] = []
        while True:
            parsed = parse_frame(self._buf, self.max_payload)
            if parsed.consumed:
                del self._buf[:parsed.consumed]
            if parsed.status is Status.NEED_MORE:
                return out
            if parsed.status is Status.FRAME:
                assert parsed.frame is not None
                self.counts.frames += 1
                self.counts.corrected_bytes += parsed.frame.corrected
                out.append(parsed.frame)
            else:
                assert parsed.error is not None
                self.counts.errors[parsed.error] = self.counts.errors.get(parsed.error, 0) + 1
                out.append(parsed.error)

    def reset(self) -> None:
        self._buf.clear()
