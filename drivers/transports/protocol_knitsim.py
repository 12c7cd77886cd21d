"""pyserial URL handler for ``knitsim://NAME`` (found by pyserial through
``serial.protocol_handler_packages``; see ``knitsim.py``)."""

from __future__ import annotations

import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from drivers.link.errors import LinkDisconnected, LinkError
from drivers.transports.knitsim import REGISTRY


class Serial(SerialBase):
    """A pyserial port whose other end is an in-process device."""

    def open(self) -> None:
        if self._port is None:
            raise SerialException("port must be given, e.g. knitsim://machine0")
        if self.is_open:
            raise SerialException("port already open")
        self._name = self.from_url(self._port)
        try:
            self._pipe = REGISTRY.connect(self._name, exclusive=bool(self._exclusive)
                                          or self._exclusive is None)
        except LinkError as exc:
            raise SerialException(str(exc)) from exc
        self._rx = bytearray()
        self.is_open = True

    def from_url(self, url: str) -> str:
        parts = urllib.parse.urlsplit(url)
        if parts.scheme != "knitsim" or not parts.netloc:
            raise SerialException(f"expected knitsim://NAME, got {url!r}")
        return parts.netloc

    def _reconfigure_port(self) -> None:
        """Baud rate and framing mean nothing in memory."""

    def close(self) -> None:
        if self.is_open:
            self.is_open = False
            self._pipe.close()
            REGISTRY.released(self._name)

    def _fill(self, timeout: float) -> None:
        try:
            self._rx += self._pipe.read(65536, timeout)
        except LinkDisconnected as exc:
            if not self._rx:
                raise SerialException(f"knitsim://{self._name}: device disconnected") from exc

    @property
    def in_waiting(self) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        self._fill(0)
        return len(self._rx)

    def read(self, size: int = 1) -> bytes:
        if not self.is_open:
            raise PortNotOpenError()
        deadline = None if self._timeout is None else time.monotonic() + self._timeout
        while len(self._rx) < size:
            left = 0.1 if deadline is None else deadline - time.monotonic()
            if left <= 0:
                break
            self._fill(left)
        out = bytes(self._rx[:size])
        del self._rx[:size]
        return out

    def write(self, data: bytes) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        try:
            self._pipe.write(bytes(data))
        except LinkDisconnected as exc:
            raise SerialException(f"knitsim://{self._name}: device disconnected") from exc
        return len(data)

    def reset_input_buffer(self) -> None:
        self._rx.clear()

    def reset_output_buffer(self) -> None:
        """Nothing is buffered on the way out."""
