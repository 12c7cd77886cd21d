"""Link control frames (kinds below 0x10) and the frozen synchronisation payloads.

SYNC / SYNC_ACK payloads start with the protocol version (major, minor) and that prefix never
changes, so any two versions can tell each other apart and refuse cleanly.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

from drivers.link.errors import MessageFormatError

PROTOCOL_VERSION = (1, 1)  # (major, minor): a different major is refused
FIRST_APP_KIND = 0x10


class Control(enum.IntEnum):
    ACK = 0x01  # payload: u32 selective-ack bitmap (bit i: seq ack+1+i is held)
    NAK = 0x02  # same payload; "I received a damaged frame"
    SYNC = 0x03  # SyncInfo from the initiator
    SYNC_ACK = 0x04  # SyncInfo from the responder, with its decision
    REJECT = 0x05  # payload like an ERROR message: code u16, kind u8, seq u16, text


class Decision(enum.IntEnum):
    CONTINUE = 0  # both sides knew each other: frames in flight are kept and resent
    RESET = 1  # someone restarted: sequences start at 0, frames in flight are dropped
    REFUSED = 2  # protocol major versions differ


_SYNC = struct.Struct(">BBIIHHHBBHB")
_DECISIONS = frozenset(int(d) for d in Decision)


@dataclass(frozen=True)
class SyncInfo:
    major: int
    minor: int
    link_id: int  # random per link object (one per process incarnation)
    peer_known: int  # link_id of the peer this side last synchronised with, 0 if none
    tx_base: int  # oldest unacknowledged sequence number
    tx_next: int  # next sequence number to be sent
    rx_next: int  # next sequence number expected
    epoch: int  # frames of other epochs are ignored after the exchange
    window: int
    max_payload: int
    decision: int = Decision.CONTINUE

    def pack(self) -> bytes:
        return _SYNC.pack(self.major, self.minor, self.link_id, self.peer_known, self.tx_base,
                          self.tx_next, self.rx_next, self.epoch, self.window, self.max_payload,
                          self.decision)

    @classmethod
    def unpack(cls, payload: bytes) -> SyncInfo:
        if len(payload) < 2:
            raise MessageFormatError("SYNC payload shorter than its version prefix",
                                     kind=Control.SYNC)
        if len(payload) < _SYNC.size:
            # an older or foreign layout: keep only the frozen version prefix
            return cls(payload[0], payload[1], 0, 0, 0, 0, 0, 0, 1, 0, Decision.REFUSED)
        info = cls(*_SYNC.unpack_from(payload))  # later minor versions may append fields
        if info.decision not in _DECISIONS:  # a damaged frame with a good CRC, or a bad peer
            raise MessageFormatError(f"SYNC decision {info.decision} is not one of "
                                     f"{sorted(_DECISIONS)}", kind=Control.SYNC)
        return info


_REJECT = struct.Struct(">HBH")


def pack_reject(code: int, kind: int, seq: int, text: str) -> bytes:
    raw = text.encode("utf-8")[:200]
    return _REJECT.pack(code, kind, seq) + raw


def unpack_reject(payload: bytes) -> tuple[int, int, int, str]:
    if len(payload) < _REJECT.size:
        raise MessageFormatError("REJECT payload shorter than 5 bytes", kind=Control.REJECT)
    code, kind, seq = _REJECT.unpack_from(payload)
    return code, kind, seq, payload[_REJECT.size:].decode("utf-8", "replace")
