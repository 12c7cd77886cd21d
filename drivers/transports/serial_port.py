"""Serial transport through pyserial: a device path or any pyserial URL.

``socket://HOST:PORT`` reaches a simulator over TCP; ``knitsim://NAME`` an in-process one (see
``knitsim.py``). Device paths are opened exclusively (flock), so a second program cannot talk
over the machine link at the same time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import serial

from drivers.link.errors import LinkDisconnected, LinkError
from drivers.transports import knitsim

knitsim.install()


# how a port closed by another thread fails inside pyserial: native ports raise OSError /
# SerialException, ``socket://`` sets its socket to None (AttributeError) and native ports
# their fd (TypeError in select); all of them mean the same thing: the port is gone
_CLOSED_PORT_ERRORS = (serial.SerialException, OSError, AttributeError, TypeError, ValueError)


class SerialTransport:
    """Adapts an open ``serial.Serial`` (or URL handler object) to ``Transport``; every failure
    of a closed or broken port, however pyserial reports it, is ``LinkDisconnected``."""

    def __init__(self, port: Any):
        self.port = port
        self._timeout: float | None = None
        # a native port counts waiting bytes exactly (FIONREAD); URL handlers such as socket://
        # only say 0 or 1, so for them the rest is read with a zero timeout (cheap to switch:
        # their reconfiguration is a no-op, unlike a native port's tcsetattr)
        self._exact_waiting = isinstance(port, serial.Serial)

    def write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except _CLOSED_PORT_ERRORS as exc:
            raise LinkDisconnected(f"{self.port.name}: write failed: {exc}") from exc

    def read(self, max_bytes: int, timeout: float) -> bytes:
        try:
            if self._timeout != timeout:
                self.port.timeout = timeout
                self._timeout = timeout
            first = self.port.read(1)  # waits up to timeout for the first byte only
            if not first or max_bytes <= 1:
                return first
            if self._exact_waiting:
                waiting = min(self.port.in_waiting, max_bytes - 1)
                return first + (self.port.read(waiting) if waiting > 0 else b"")
            self.port.timeout = 0
            self._timeout = 0
            return first + self.port.read(max_bytes - 1)
        except _CLOSED_PORT_ERRORS as exc:
            raise LinkDisconnected(f"{self.port.name}: read failed: {exc}") from exc

    def close(self) -> None:
        try:
            self.port.close()
        except _CLOSED_PORT_ERRORS:
            pass  # closing twice, or under another thread's call: closed either way


def open_serial(port: str, baudrate: int = 115200, *, exclusive: bool = True,
                opener: Callable[..., Any] = serial.serial_for_url) -> SerialTransport:
    """Open ``port`` (``/dev/ttyUSB0``, ``COM3``, ``socket://127.0.0.1:5000``,
    ``knitsim://machine0`` ...) as a ``Transport``."""
    if not port:
        raise LinkError("no port given; pass a device path or URL, e.g. --port /dev/ttyUSB0 "
                        "or --port socket://127.0.0.1:5000")
    kwargs: dict[str, Any] = {"baudrate": baudrate, "timeout": 0.05, "write_timeout": 10.0}
    if "://" not in port:
        kwargs["exclusive"] = exclusive
    try:
        handle = opener(port, **kwargs)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise LinkDisconnected(f"cannot open {port}: {exc}; check the cable, the path and that "
                               f"no other program holds the port") from exc
    return SerialTransport(handle)
