"""The ``knitsim://NAME`` serial URL: an in-process device reached through ``serial_for_url``.

A device registers a connect callback under a name; every time the host opens
``knitsim://NAME``, a fresh in-memory ``transport_pair`` is made, the device end handed to the
callback (which must return quickly: start or wake a device loop) and the host end wrapped as a
pyserial port, so the production path ``serial_for_url(url)`` is the same in tests. The registry
is necessarily process-wide, because pyserial finds handlers by module name; ``Registry``
instances other than ``REGISTRY`` serve tests that want isolation.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import serial

from drivers.link.errors import LinkError
from drivers.link.transport import PipeTransport, Transport, transport_pair

ConnectCallback = Callable[[Transport], None]


class Registry:
    def __init__(self) -> None:
        self._devices: dict[str, ConnectCallback] = {}
        self._open: set[str] = set()
        self._lock = threading.Lock()

    def register(self, name: str, on_connect: ConnectCallback) -> str:
        """Register a device; returns its URL."""
        if not name or "/" in name or "?" in name:
            raise ValueError(f"device name {name!r} must be non-empty without '/' or '?'")
        with self._lock:
            self._devices[name] = on_connect
        return f"knitsim://{name}"

    def unregister(self, name: str) -> None:
        with self._lock:
            self._devices.pop(name, None)

    def names(self) -> list[str]:
        with self._lock:
            return sorted(self._devices)

    def connect(self, name: str, exclusive: bool = True) -> PipeTransport:
        """Host side of a new connection to ``name`` (device callback already called)."""
        with self._lock:
            callback = self._devices.get(name)
            if callback is None:
                known = ", ".join(sorted(self._devices)) or "none"
                raise LinkError(f"no in-process device named {name!r} (registered: {known})")
            if exclusive and name in self._open:
                raise LinkError(f"knitsim://{name} is already open (exclusive access)")
            self._open.add(name)
        host, device = transport_pair()
        callback(device)
        return host

    def released(self, name: str) -> None:
        with self._lock:
            self._open.discard(name)


REGISTRY = Registry()

_installed = False


def install() -> None:
    """Make pyserial's ``serial_for_url`` know ``knitsim://`` (idempotent)."""
    global _installed
    if _installed:
        return
    if "drivers.transports" not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append("drivers.transports")
    _installed = True
