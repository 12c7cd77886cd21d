"""``start_simulator(...)``: a simulated machine served in this process, reachable by URL.

Kinds of endpoint (what the host opens):

* ``"tcp"``: a listening socket on 127.0.0.1 (ephemeral port unless given): ``socket://…``;
  another address needs ``allow_remote`` and a ``token`` the hosts must send in their HELLO;
* ``"knitsim"``: the in-process pyserial URL ``knitsim://NAME`` (fastest; tests and demo);
* ``"pty"``: a pseudo-terminal whose path the host opens like a serial device (Linux/macOS);
* ``"usb"``: ``usb://1209:4b53`` through the simulator's pyusb backend (``handle.usb_backend``
  must be passed to ``open_port``; ``handle.connect()`` does that).

The handle owns every thread it started; ``stop()`` ends them and closes the endpoint.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drivers.link.control import PROTOCOL_VERSION
from drivers.link.errors import LinkError
from drivers.link.transport import Transport
from drivers.session.ports import open_port
from planner.profile import MachineProfile
from simulators.device import DeviceLoop
from simulators.faults import FaultPlan
from simulators.machine import SimulatedMachine
from simulators.ownership import DEAD_AFTER
from simulators.tcp_endpoint import RemoteRefused

KINDS = ("tcp", "knitsim", "pty", "usb")
_names = itertools.count(1)


@dataclass
class SimulatorHandle:
    url: str
    kind: str
    machine: SimulatedMachine
    device: DeviceLoop
    usb_backend: Any = None
    _closers: list[Callable[[], None]] = field(default_factory=list)

    def connect_factory(self) -> Callable[[], Transport]:
        """What ``MachineSession(connect=…)`` needs to reach this simulator."""
        return open_port(self.url, usb_backend=self.usb_backend)

    def stop(self) -> None:
        self.device.stop()
        for close in reversed(self._closers):
            close()
        self._closers.clear()

    def __enter__(self) -> SimulatorHandle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def start_simulator(profile: MachineProfile | None = None, *, kind: str = "tcp",
                    store: str | Path | None = None, faults: FaultPlan | None = None,
                    speed: float | None = None, name: str | None = None,
                    host: str = "127.0.0.1", port: int = 0, baudrate: int | None = None,
                    version: tuple[int, int] = PROTOCOL_VERSION,
                    fabric_out: str | Path | None = None,
                    journal: str | Path | None = None, allow_remote: bool = False,
                    token: str = "", dead_after: float = DEAD_AFTER) -> SimulatorHandle:
    """Start a simulated machine behind an endpoint of ``kind`` (see the module docstring)."""
    if kind not in KINDS:
        raise ValueError(f"simulator endpoint {kind!r} unknown; use one of {', '.join(KINDS)}")
    machine = SimulatedMachine(profile, store=store, speed=speed, fabric_out=fabric_out,
                               journal=journal)
    if allow_remote and not token:
        raise RemoteRefused("serving beyond loopback needs a shared token (--token-file FILE)")
    device = DeviceLoop(machine, faults, version=version, token=token, dead_after=dead_after)
    handle = SimulatorHandle("", kind, machine, device)
    if kind == "tcp":
        from simulators.tcp_endpoint import TcpEndpoint

        endpoint = TcpEndpoint(host, port, allow_remote=allow_remote)
        stop = threading.Event()

        def accept_loop() -> None:
            while not stop.is_set():
                try:
                    conn = endpoint.accept(timeout=0.1)
                except LinkError:
                    return
                if conn is not None:
                    device.attach(conn)

        acceptor = threading.Thread(target=accept_loop, name="knit-sim-accept", daemon=True)
        acceptor.start()
        handle.url = endpoint.url

        def close_tcp() -> None:
            stop.set()
            acceptor.join(timeout=2.0)
            endpoint.close()

        handle._closers.append(close_tcp)
    elif kind == "knitsim":
        from simulators.serial_url import register, unregister

        label = name or f"sim{next(_names)}"
        handle.url = register(label, device.attach)
        handle._closers.append(lambda: unregister(label))
    elif kind == "pty":
        from simulators.pty_endpoint import PtyEndpoint, PtyTransport

        endpoint = PtyEndpoint(baudrate)
        handle.url = endpoint.path
        # a pty is never re-plugged: after a (fault) cut the device reads the same master again
        device.on_drop = lambda: device.attach(PtyTransport(endpoint.master, baudrate))
        device.attach(endpoint.transport)
        handle._closers.append(endpoint.close)
    else:
        from simulators.usb_backend import SimUsbBackend

        backend = SimUsbBackend(device.attach)
        handle.usb_backend = backend
        handle.url = f"usb://{backend.vid:04x}:{backend.pid:04x}"
    device.start()
    return handle
