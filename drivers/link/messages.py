"""Application messages: kinds, payload layouts, encode / decode.

Every message is a frozen dataclass with a ``KIND`` (the frame kind) and a fixed layout of
big-endian fields; strings are u16 length + UTF-8, byte strings u32 length + bytes, lists of
carriers u8 count + u8 each. ``encode(msg) -> (kind, payload)`` and
``decode(kind, payload) -> message`` (``MessageFormatError`` with ``kind`` set on a bad
payload, so the receiver can answer ERROR BAD_PAYLOAD / UNKNOWN_TYPE). ``Hello`` and ``Ident``
are frozen: their layouts never change, so version checks work across versions. Requests (host →
device) are answered by one reply: ``Ok`` (echoing the request kind), ``Error`` or the reply named
in the docstring. drivers/PROTOCOL.md is the reference table.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from drivers.link.control import PROTOCOL_VERSION, Control, unpack_reject
from drivers.link.error_codes import ErrorCode, describe
from drivers.link.errors import MessageFormatError, ProtocolVersionError


class DeviceState(enum.IntEnum):
    """The device's own state as reported in STATUS_REPORT and STATE events."""

    IDLE = 0
    UPLOADING = 1
    READY = 2  # a committed file is selected and can be started
    KNITTING = 3
    PAUSED = 4
    FINISHED = 5
    FAULT = 6


# field codecs: (name, struct format) or special markers
_STR, _BYTES, _LIST8, _SHA = "str", "bytes", "list8", "sha256"


class _Writer:
    def __init__(self) -> None:
        self.out = bytearray()

    def put(self, codec: str, value: Any) -> None:
        if codec == _STR:
            raw = str(value).encode("utf-8")
            if len(raw) > 0xFFFF:
                raise ValueError("string longer than 65535 bytes")
            self.out += struct.pack(">H", len(raw)) + raw
        elif codec == _BYTES:
            self.out += struct.pack(">I", len(value)) + bytes(value)
        elif codec == _LIST8:
            items = list(value)
            if len(items) > 255:
                raise ValueError("list longer than 255 items")
            self.out += bytes([len(items), *items])
        elif codec == _SHA:
            if len(value) != 32:
                raise ValueError("SHA-256 digest must be 32 bytes")
            self.out += bytes(value)
        else:
            self.out += struct.pack(">" + codec, value)


class _Reader:
    def __init__(self, data: bytes, kind: int):
        self.data = data
        self.pos = 0
        self.kind = kind

    def _take(self, n: int, what: str) -> bytes:
        if self.pos + n > len(self.data):
            raise MessageFormatError(
                f"message 0x{self.kind:02X}: payload ends inside field {what!r} "
                f"(byte {self.pos}, {len(self.data)} bytes in all)", kind=self.kind)
        part = self.data[self.pos:self.pos + n]
        self.pos += n
        return part

    def get(self, codec: str, name: str) -> Any:
        if codec == _STR:
            (n,) = struct.unpack(">H", self._take(2, name))
            raw = self._take(n, name)
            try:
                return raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise MessageFormatError(f"message 0x{self.kind:02X}: field {name!r} is not "
                                         f"UTF-8", kind=self.kind) from exc
        if codec == _BYTES:
            (n,) = struct.unpack(">I", self._take(4, name))
            return self._take(n, name)
        if codec == _LIST8:
            (n,) = self._take(1, name)
            return tuple(self._take(n, name))
        if codec == _SHA:
            return self._take(32, name)
        size = struct.calcsize(">" + codec)
        return struct.unpack(">" + codec, self._take(size, name))[0]


class AppMessage:
    """Base of every application message: its ``KIND`` byte and a ``LAYOUT`` that packs and
    unpacks its dataclass fields in order (the device side types its replies with it)."""

    KIND: ClassVar[int]
    LAYOUT: ClassVar[tuple[str, ...]] = ()  # one codec per dataclass field, in order

    def pack(self) -> bytes:
        w = _Writer()
        for f, codec in zip(fields(self), self.LAYOUT, strict=True):  # type: ignore[arg-type]
            w.put(codec, getattr(self, f.name))
        return bytes(w.out)

    #: Fields from this index on were appended in a later minor version: a payload may end
    #: before them (an older peer), and they take their defaults.
    OPTIONAL_FROM: ClassVar[int | None] = None

    @classmethod
    def unpack(cls, payload: bytes) -> Any:
        r = _Reader(payload, cls.KIND)
        values = []
        for i, (f, codec) in enumerate(zip(fields(cls), cls.LAYOUT, strict=True)):  # type: ignore
            if cls.OPTIONAL_FROM is not None and i >= cls.OPTIONAL_FROM and r.pos == len(payload):
                break
            values.append(r.get(codec, f.name))
        if r.pos != len(payload) and cls.KIND not in _EXTENSIBLE:
            raise MessageFormatError(f"message 0x{cls.KIND:02X}: {len(payload) - r.pos} bytes "
                                     f"after the last field", kind=cls.KIND)
        return cls(*values)


# --- identification (frozen) ------------------------------------------------------------------

@dataclass(frozen=True)
class Hello(AppMessage):
    """Host → device, first message. Reply: ``Ident``. FROZEN layout."""

    KIND: ClassVar[int] = 0x10
    LAYOUT: ClassVar[tuple[str, ...]] = ("B", "B", _STR, _STR, "I", "B", _STR)
    OPTIONAL_FROM: ClassVar[int | None] = 3  # 1.1 appended host_id … token
    major: int = PROTOCOL_VERSION[0]
    minor: int = PROTOCOL_VERSION[1]
    host: str = "knit-station"  # for people: program, pid, computer
    host_id: str = ""  # who holds the machine: one id per host computer (1.1)
    session: int = 0  # random per host session, the same across its reconnects (1.1)
    flags: int = 0  # bit 0 TAKE_OVER: take the machine from a host that crashed (1.1)
    token: str = ""  # the machine's shared secret, when it listens beyond loopback (1.1)


HELLO_TAKE_OVER = 0x01


@dataclass(frozen=True)
class Ident(AppMessage):
    """Device → host, answer to ``Hello``. FROZEN layout (later versions may append fields)."""

    KIND: ClassVar[int] = 0x11
    LAYOUT: ClassVar[tuple[str, ...]] = ("B", "B", _STR, "B", "H", _STR, "I")
    major: int
    minor: int
    model: str  # e.g. "SWG091N2"
    gauge: int  # needles per inch
    needles: int  # needles per bed
    firmware: str
    max_file: int  # largest file the store accepts, bytes


def check_version(ident: Ident, mine: tuple[int, int] = PROTOCOL_VERSION) -> None:
    """Raise ``ProtocolVersionError`` (once, no retry) when the major versions differ."""
    if ident.major != mine[0]:
        raise ProtocolVersionError(
            f"machine {ident.model} (firmware {ident.firmware}) speaks protocol "
            f"{ident.major}.{ident.minor}, this host {mine[0]}.{mine[1]}; update the host "
            f"software or the machine firmware so the major versions match")


# --- generic replies --------------------------------------------------------------------------

@dataclass(frozen=True)
class Ok(AppMessage):
    """Device → host: the request of kind ``request`` was carried out."""

    KIND: ClassVar[int] = 0x12
    LAYOUT: ClassVar[tuple[str, ...]] = ("B",)
    request: int


@dataclass(frozen=True)
class Error(AppMessage):
    """Either way: the request of kind ``request`` failed with ``code`` (error_codes.py)."""

    KIND: ClassVar[int] = 0x13
    LAYOUT: ClassVar[tuple[str, ...]] = ("H", "B", _STR)
    code: int
    request: int
    text: str

    def describe(self) -> str:
        return f"{describe(self.code)} ({self.text})" if self.text else describe(self.code)


# --- upload -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class UploadBegin(AppMessage):
    """Host → device: announce a file. Reply: ``UploadReady`` with the offset to continue from
    (0 for a new file; the bytes already held when the same name + size + digest was begun
    before, so an interrupted upload resumes)."""

    KIND: ClassVar[int] = 0x20
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR, "Q", _SHA)
    name: str
    size: int
    sha256: bytes


@dataclass(frozen=True)
class UploadReady(AppMessage):
    KIND: ClassVar[int] = 0x21
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR, "Q")
    name: str
    offset: int


@dataclass(frozen=True)
class UploadChunk(AppMessage):
    """Host → device: file bytes at ``offset``. No reply per chunk (the link acknowledges);
    a chunk beyond the bytes held gets ``Error(OFFSET_GAP)``, one before it is accepted again
    (idempotent)."""

    KIND: ClassVar[int] = 0x22
    LAYOUT: ClassVar[tuple[str, ...]] = ("Q", _BYTES)
    offset: int
    data: bytes


CHUNK_OVERHEAD = 12  # UploadChunk payload bytes around the data


@dataclass(frozen=True)
class UploadVerify(AppMessage):
    """Host → device. Reply: ``VerifyReport`` of what the device holds."""

    KIND: ClassVar[int] = 0x23
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR,)
    name: str


@dataclass(frozen=True)
class VerifyReport(AppMessage):
    KIND: ClassVar[int] = 0x24
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR, "Q", _SHA)
    name: str
    length: int
    sha256: bytes


@dataclass(frozen=True)
class UploadCommit(AppMessage):
    """Host → device: store the verified file under its name. Reply: ``Ok`` or ``Error``
    (NOT_VERIFIED, VERIFY_MISMATCH, validation codes 0x03xx)."""

    KIND: ClassVar[int] = 0x25
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR,)
    name: str


# --- job control ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Start(AppMessage):
    """Host → device: knit the committed file ``name`` from course ``from_course`` (1-based).
    Reply: ``Ok`` / ``Error``."""

    KIND: ClassVar[int] = 0x30
    LAYOUT: ClassVar[tuple[str, ...]] = (_STR, "I")
    name: str
    from_course: int = 1


@dataclass(frozen=True)
class Pause(AppMessage):
    KIND: ClassVar[int] = 0x31


@dataclass(frozen=True)
class Resume(AppMessage):
    KIND: ClassVar[int] = 0x32


@dataclass(frozen=True)
class Abort(AppMessage):
    KIND: ClassVar[int] = 0x33


@dataclass(frozen=True)
class Clear(AppMessage):
    """Host → device: the operator cleared a jam (1.1). Reply: ``Ok`` / ``Error``."""

    KIND: ClassVar[int] = 0x34


# --- status and events ------------------------------------------------------------------------

@dataclass(frozen=True)
class StatusRequest(AppMessage):
    """Host → device. Reply: ``StatusReport``."""

    KIND: ClassVar[int] = 0x40


@dataclass(frozen=True)
class StatusReport(AppMessage):
    KIND: ClassVar[int] = 0x41
    LAYOUT: ClassVar[tuple[str, ...]] = ("B", _STR, "I", "I", "I", _LIST8, "Q", "H", _SHA, "I",
                                         _STR)
    state: int  # DeviceState
    file: str  # selected / knitting file, "" if none
    course: int  # last completed course, 0 before the first
    courses: int  # courses in the file
    passes: int  # carriage passes done
    carriers: tuple[int, ...]  # carriers in
    upload_offset: int  # bytes held of the upload in progress
    fault: int  # error code of the last fault, 0 if none
    sha256: bytes = bytes(32)  # digest of ``file`` as the machine holds it (zeros if none)
    fault_course: int = 0  # course the last fault stopped in (0 if none)
    fault_reason: str = ""  # the machine's words for the last fault


@dataclass(frozen=True)
class StateEvent(AppMessage):
    """Device → host, unsolicited: the device changed state."""

    KIND: ClassVar[int] = 0x50
    LAYOUT: ClassVar[tuple[str, ...]] = ("B", "B")
    state: int
    previous: int


@dataclass(frozen=True)
class ProgressEvent(AppMessage):
    """Device → host, unsolicited: course ``course`` of ``courses`` done."""

    KIND: ClassVar[int] = 0x51
    LAYOUT: ClassVar[tuple[str, ...]] = ("I", "I", "I", _LIST8)
    course: int
    courses: int
    passes: int
    carriers: tuple[int, ...]


@dataclass(frozen=True)
class FaultEvent(AppMessage):
    """Device → host, unsolicited: the job stopped at ``course`` for ``code`` / ``reason``."""

    KIND: ClassVar[int] = 0x52
    LAYOUT: ClassVar[tuple[str, ...]] = ("H", "I", _STR)
    code: int
    course: int
    reason: str


# --- closing ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Bye(AppMessage):
    """Host → device before closing. Reply: ``ByeAck`` — sent after every queued event, so the
    host that waits for it has seen the last event."""

    KIND: ClassVar[int] = 0x70


@dataclass(frozen=True)
class ByeAck(AppMessage):
    KIND: ClassVar[int] = 0x71


@dataclass(frozen=True)
class Rejected:
    """The peer's link refused a frame of ``kind`` (link REJECT; not an application message)."""

    KIND: ClassVar[int] = Control.REJECT
    code: int
    kind: int
    seq: int
    text: str


MESSAGE_TYPES: dict[int, type[AppMessage]] = {
    cls.KIND: cls for cls in (Hello, Ident, Ok, Error, UploadBegin, UploadReady, UploadChunk,
                              UploadVerify, VerifyReport, UploadCommit, Start, Pause, Resume,
                              Abort, Clear, StatusRequest, StatusReport, StateEvent, ProgressEvent,
                              FaultEvent, Bye, ByeAck)
}
KINDS = frozenset(MESSAGE_TYPES)  # pass as ReliableLink(accept_kinds=KINDS)
_EXTENSIBLE = frozenset({Ident.KIND, Hello.KIND})

AnyMessage = Any  # one of the dataclasses above


def encode(msg: AppMessage) -> tuple[int, bytes]:
    """``(kind, payload)`` for ``ReliableLink.send``."""
    return msg.KIND, msg.pack()


def decode(kind: int, payload: bytes) -> AnyMessage:
    """The message dataclass for a received frame; ``MessageFormatError`` if it cannot be."""
    if kind == Control.REJECT:
        return Rejected(*unpack_reject(payload))
    cls = MESSAGE_TYPES.get(kind)
    if cls is None:
        raise MessageFormatError(f"unknown message kind 0x{kind:02X}", kind=kind)
    return cls.unpack(payload)


def error_for(exc: MessageFormatError, request: int) -> Error:
    """The ``Error`` reply a receiver sends for a payload it could not decode."""
    code = ErrorCode.UNKNOWN_TYPE if exc.kind not in MESSAGE_TYPES else ErrorCode.BAD_PAYLOAD
    return Error(code, request & 0xFF, str(exc))


def send_message(link: Any, msg: AppMessage, timeout: float | None = None) -> None:
    """``link.send(*encode(msg))`` for a ``ReliableLink``."""
    kind, payload = encode(msg)
    link.send(kind, payload, timeout=timeout)


def receive_message(link: Any, timeout: float) -> AnyMessage | None:
    """The next decoded message from a ``ReliableLink``, or None after ``timeout``."""
    got = link.receive(timeout)
    return None if got is None else decode(got.kind, got.payload)
