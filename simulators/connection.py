"""A new connection at the device, before it is served: who is calling?

The host speaks first with SYNC, whose ``link_id`` names its link object (one per host
session). ``PendingConnection`` reads the connection until that SYNC arrives, keeping every
byte, so the device can decide: the link id of the host it already serves means that host
reconnected (its link continues, frames in flight survive), any other is a new caller that gets
a link of its own. ``ReplayTransport`` then gives the link the bytes read so far before the
rest, so nothing the host sent is lost by looking.
"""

from __future__ import annotations

import time

from drivers.link.control import Control, SyncInfo
from drivers.link.errors import MessageFormatError
from drivers.link.frame import Frame, FrameDecoder
from drivers.link.transport import Transport

#: Bytes a caller may send before its SYNC (line noise, a stale frame) before it is dropped.
MAX_PREFIX = 64 * 1024


class ReplayTransport:
    """``inner`` with ``prefix`` read first."""

    def __init__(self, inner: Transport, prefix: bytes):
        self.inner = inner
        self._prefix = bytearray(prefix)

    def write(self, data: bytes) -> None:
        self.inner.write(data)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._prefix:
            out = bytes(self._prefix[:max_bytes])
            del self._prefix[:max_bytes]
            return out
        return self.inner.read(max_bytes, timeout)

    def close(self) -> None:
        self.inner.close()


class PendingConnection:
    """A connection read (without blocking) until its first SYNC frame."""

    def __init__(self, transport: Transport):
        self.transport = transport
        self.opened = time.monotonic()
        self._seen = bytearray()
        self._decoder = FrameDecoder()
        self.link_id: int | None = None  # the caller's link id, once its SYNC arrived

    def poll(self) -> bool:
        """Read what arrived; True once the SYNC is in (``LinkError`` if the line broke)."""
        data = self.transport.read(4096, 0.0)
        if not data:
            return False
        self._seen += data
        for item in self._decoder.feed(data):
            if isinstance(item, Frame) and item.kind == Control.SYNC:
                try:
                    self.link_id = SyncInfo.unpack(item.payload).link_id
                except MessageFormatError:
                    continue
                return True
        if len(self._seen) > MAX_PREFIX:
            self._seen = self._seen[-MAX_PREFIX:]
        return False

    def replay(self) -> ReplayTransport:
        """The transport with every byte read so far put back in front."""
        return ReplayTransport(self.transport, bytes(self._seen))
