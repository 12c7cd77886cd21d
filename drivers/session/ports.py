"""``open_port(url)``: the connect factory a ``MachineSession`` calls for every (re)connection.

URL forms (the transport is chosen by the scheme):

* ``usb://VID:PID`` or ``usb://VID:PID/SERIAL`` (hex ids, e.g. ``usb://1209:4b53``): pyusb bulk
  endpoints; ``usb_backend`` injects a backend (the simulator's in tests, libusb by default);
* ``socket://HOST:PORT`` or ``tcp://HOST:PORT``: TCP (``drivers.transports.tcp``; a simulator
  or a network link box);
* ``knitsim://NAME`` (an in-process simulator), ``rfc2217://…`` and any other
  pyserial URL, or a device path (``/dev/ttyUSB0``, a pty such as ``/dev/pts/3``, ``COM3``):
  pyserial, device paths opened exclusively.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from drivers.link.transport import Transport
from planner.errors import InputError

_USB = re.compile(r"^usb://([0-9a-fA-F]{1,4}):([0-9a-fA-F]{1,4})(?:/(.+))?$")


class PortError(InputError):
    """A port URL that names no transport (says which forms are accepted)."""


def open_port(url: str, *, usb_backend: Any = None,
              baudrate: int = 115200) -> Callable[[], Transport]:
    """A factory opening a fresh transport to ``url`` each time it is called."""
    url = url.strip()
    if not url:
        raise PortError("empty port: give a device path (/dev/ttyUSB0), socket://HOST:PORT, "
                        "knitsim://NAME or usb://VID:PID")
    if url.startswith("usb:"):
        match = _USB.match(url)
        if match is None:
            raise PortError(f"bad USB port {url!r}: expected usb://VID:PID or "
                            "usb://VID:PID/SERIAL with hex ids, e.g. usb://1209:4b53")
        vid, pid = int(match[1], 16), int(match[2], 16)
        serial_number = match[3]

        def usb_connect() -> Transport:
            from drivers.transports.usb_bulk import open_usb

            return open_usb(vid, pid, backend=usb_backend, serial_number=serial_number)

        return usb_connect
    if url.startswith(("tcp://", "socket://")):
        def tcp_connect() -> Transport:
            from drivers.transports.tcp import open_tcp

            return open_tcp(url)

        return tcp_connect

    def serial_connect() -> Transport:
        from drivers.transports.serial_port import open_serial

        return open_serial(url, baudrate)

    return serial_connect

