"""Device end of a pseudo-terminal: the host opens ``endpoint.path`` like a real serial port.

The endpoint keeps its own slave fd open, so the host may close and reopen the port without the
device seeing EIO (the link's SYNC exchange notices the reconnect). A pty has no bandwidth;
``baudrate`` throttles both directions to 10 bits per byte (8N1) so timings resemble a cable.
Linux / macOS only.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty

from drivers.link.errors import LinkDisconnected


class _Throttle:
    def __init__(self, baudrate: int | None):
        self.byte_time = 0.0 if not baudrate else 10.0 / baudrate
        self.next_free = 0.0
        self.lock = threading.Lock()

    def budget(self) -> int:
        """Bytes the line could have carried by now (0 if busy)."""
        if not self.byte_time:
            return 1 << 16
        now = time.monotonic()
        with self.lock:
            if self.next_free < now - 0.02:
                self.next_free = now - 0.02  # a quiet line banks at most 20 ms of bytes
            return max(0, int((now - self.next_free) / self.byte_time))

    def spend(self, n: int) -> None:
        if not self.byte_time:
            return
        with self.lock:
            self.next_free = max(self.next_free, time.monotonic() - 0.02) + n * self.byte_time
            wait = self.next_free - time.monotonic()
        if wait > 0:
            time.sleep(wait)


class PtyTransport:
    """The device side (master fd) of a pty as a ``Transport``."""

    def __init__(self, master: int, baudrate: int | None):
        self.master = master
        self._rx = _Throttle(baudrate)
        self._tx = _Throttle(baudrate)
        self._closed = False

    def write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            if self._closed:
                raise LinkDisconnected("pty endpoint closed")
            step = len(view) if not self._tx.byte_time else min(len(view), 256)
            self._tx.spend(step)
            try:
                n = os.write(self.master, view[:step])
            except BlockingIOError:
                time.sleep(0.005)
                continue
            except OSError as exc:
                raise LinkDisconnected(f"pty write failed: {exc}") from exc
            view = view[n:]

    def read(self, max_bytes: int, timeout: float) -> bytes:
        if self._closed:
            raise LinkDisconnected("pty endpoint closed")
        deadline = time.monotonic() + timeout
        while True:
            allowed = min(max_bytes, self._rx.budget())
            left = deadline - time.monotonic()
            if allowed == 0:
                if left <= 0:
                    return b""
                time.sleep(min(left, self._rx.byte_time * 16))
                continue
            ready, _, _ = select.select([self.master], [], [], max(left, 0))
            if not ready:
                return b""
            try:
                data = os.read(self.master, allowed)
            except OSError as exc:
                raise LinkDisconnected(f"pty read failed: {exc}") from exc
            self._rx.spend(len(data))
            return data

    def close(self) -> None:
        self._closed = True


class PtyEndpoint:
    """Opens a pty; ``path`` is what the host opens, ``transport`` what the device uses."""

    def __init__(self, baudrate: int | None = None):
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)
        self.transport = PtyTransport(self.master, baudrate)

    def close(self) -> None:
        self.transport.close()
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self) -> PtyEndpoint:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
