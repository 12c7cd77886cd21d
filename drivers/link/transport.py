"""The byte-stream interface every transport adapts to, an in-memory pair and fault injection.

A ``Transport`` is a full-duplex byte stream; the host end and the device end have the same
shape. ``read`` returns ``b""`` when nothing arrived within ``timeout`` seconds; reading or
writing a closed or broken stream raises ``LinkDisconnected``. One thread may read while another
writes (the reliable link does exactly that).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from typing import Protocol, runtime_checkable

import numpy as np

from drivers.link.errors import LinkDisconnected


@runtime_checkable
class Transport(Protocol):
    def write(self, data: bytes) -> None: ...

    def read(self, max_bytes: int, timeout: float) -> bytes: ...

    def close(self) -> None: ...


class _Pipe:
    """One direction of an in-memory stream: a byte queue with an optional capacity."""

    def __init__(self, capacity: int | None):
        self.buf: deque[bytes] = deque()
        self.size = 0
        self.capacity = capacity
        self.closed = False
        self.cond = threading.Condition()

    def put(self, data: bytes) -> None:
        with self.cond:
            view = memoryview(data)
            while view:
                if self.closed:
                    raise LinkDisconnected("in-memory stream closed by the peer")
                room = len(view) if self.capacity is None else self.capacity - self.size
                if room <= 0:
                    self.cond.wait(0.1)
                    continue
                part = bytes(view[:room])
                self.buf.append(part)
                self.size += len(part)
                view = view[room:]
                self.cond.notify_all()

    def get(self, max_bytes: int, timeout: float) -> bytes:
        deadline = time.monotonic() + max(timeout, 0.0)
        with self.cond:
            while not self.buf:
                if self.closed:
                    raise LinkDisconnected("in-memory stream closed by the peer")
                left = deadline - time.monotonic()
                if left <= 0:
                    return b""
                self.cond.wait(left)
            out = bytearray()
            while self.buf and len(out) < max_bytes:
                part = self.buf.popleft()
                take = max_bytes - len(out)
                if len(part) > take:
                    self.buf.appendleft(part[take:])
                    part = part[:take]
                out += part
            self.size -= len(out)
            self.cond.notify_all()
            return bytes(out)

    def shut(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


class PipeTransport:
    """One end of an in-memory connected pair (see ``transport_pair``)."""

    def __init__(self, rx: _Pipe, tx: _Pipe, name: str):
        self._rx = rx
        self._tx = tx
        self.name = name
        self._closed = False

    def write(self, data: bytes) -> None:
        if self._closed:
            raise LinkDisconnected(f"{self.name}: write on a closed stream")
        self._tx.put(bytes(data))

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._closed:
            raise LinkDisconnected(f"{self.name}: read on a closed stream")
        return self._rx.get(max_bytes, timeout)

    def close(self) -> None:
        self._closed = True
        self._rx.shut()
        self._tx.shut()


def transport_pair(capacity: int | None = 1 << 16) -> tuple[PipeTransport, PipeTransport]:
    """Two connected in-memory ends ``(host, device)``; closing either breaks both.

    ``capacity`` bounds the bytes buffered per direction so a fast writer blocks like it would on
    a real port (``None`` for unbounded).
    """
    a_to_b, b_to_a = _Pipe(capacity), _Pipe(capacity)
    return PipeTransport(b_to_a, a_to_b, "host"), PipeTransport(a_to_b, b_to_a, "device")


class FaultyTransport:
    """Wraps a transport and damages the bytes passing through it (reproducible from ``seed``).

    ``corrupt_rate``: probability that a byte is replaced by a different value;
    ``drop_rate``: probability that a byte is lost; ``disconnect_every``: after that many bytes
    (both directions counted) the inner transport is closed and ``LinkDisconnected`` raised, so each
    connection lives that long. ``direction`` chooses which way faults apply: ``"write"``,
    ``"read"`` or ``"both"``. Counters of what was done are kept in ``corrupted``, ``dropped``,
    ``passed``.
    """

    def __init__(self, inner: Transport, corrupt_rate: float = 0.0, drop_rate: float = 0.0,
                 disconnect_every: int | None = None, seed: int = 0, direction: str = "both"):
        for name, rate in (("corrupt_rate", corrupt_rate), ("drop_rate", drop_rate)):
            if not 0.0 <= rate <= 1.0:
                raise ValueError(f"{name} must be within [0, 1], got {rate}")
        if disconnect_every is not None and disconnect_every <= 0:
            raise ValueError(f"disconnect_every must be a positive byte count, got "
                             f"{disconnect_every}")
        if direction not in ("write", "read", "both"):
            raise ValueError(f"direction must be 'write', 'read' or 'both', got {direction!r}")
        self.inner = inner
        self.corrupt_rate = corrupt_rate
        self.drop_rate = drop_rate
        self.disconnect_every = disconnect_every
        self.direction = direction
        self._rng = np.random.default_rng(seed)
        self._lock = threading.Lock()
        self.corrupted = 0
        self.dropped = 0
        self.passed = 0
        self._broken = False

    def _damage(self, data: bytes) -> bytes:
        if not data or (self.corrupt_rate == 0.0 and self.drop_rate == 0.0):
            return data
        buf = np.frombuffer(data, dtype=np.uint8).copy()
        if self.drop_rate:
            keep = self._rng.random(len(buf)) >= self.drop_rate
            self.dropped += int(len(buf) - keep.sum())
            buf = buf[keep]
        if self.corrupt_rate:
            hit = self._rng.random(len(buf)) < self.corrupt_rate
            # XOR with 1..255: a corrupted byte always differs from the original
            buf[hit] ^= self._rng.integers(1, 256, int(hit.sum()), dtype=np.uint8)
            self.corrupted += int(hit.sum())
        return buf.tobytes()

    def _count(self, n: int) -> int:
        """Count ``n`` bytes; return how many may pass before the planned disconnect."""
        if self._broken:
            raise LinkDisconnected("fault injection: connection cut")
        if self.disconnect_every is None:
            self.passed += n
            return n
        allowed = min(n, self.disconnect_every - self.passed)
        self.passed += allowed
        return allowed

    def _cut(self) -> None:
        self._broken = True
        self.inner.close()
        raise LinkDisconnected(f"fault injection: connection cut after {self.passed} bytes")

    def write(self, data: bytes) -> None:
        with self._lock:
            allowed = self._count(len(data))
            part = data[:allowed]
            if self.direction in ("write", "both"):
                part = self._damage(part)
        if part:
            self.inner.write(part)
        if allowed < len(data):
            with self._lock:
                self._cut()

    def read(self, max_bytes: int, timeout: float) -> bytes:
        with self._lock:
            if self._broken:
                raise LinkDisconnected("fault injection: connection cut")
        data = self.inner.read(max_bytes, timeout)
        with self._lock:
            allowed = self._count(len(data))
            part = data[:allowed]
            if self.direction in ("read", "both"):
                part = self._damage(part)
            if allowed < len(data):
                self._broken = True
                self.inner.close()
        return part

    def close(self) -> None:
        self._broken = True
        self.inner.close()
