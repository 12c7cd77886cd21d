"""The same link test over every way in: pty, TCP (socket://), knitsim:// and the pyusb backend.

A device loop echoes every message; the host sends messages of many sizes, disconnects,
reconnects, reattaches and goes on. Also: exclusive open, port discovery, serial errors.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass

import pytest

from drivers.link import LinkDisconnected, LinkError, ReliableLink, Transport
from drivers.transports.discovery import find_ports, list_ports
from drivers.transports.knitsim import Registry
from drivers.transports.serial_port import open_serial
from drivers.transports.usb_bulk import open_usb
from simulators import serial_url
from simulators.pty_endpoint import PtyEndpoint
from simulators.tcp_endpoint import TcpEndpoint
from simulators.usb_backend import SimUsbBackend


class EchoDevice:
    """A device loop: one responder link, reattached to every new transport."""

    def __init__(self):
        self.link: ReliableLink | None = None
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def attach(self, transport):
        with self.lock:
            if self.link is None:
                self.link = ReliableLink(transport, initiator=False)
            else:
                self.link.reattach(transport)

    def _run(self):
        while not self.stop.is_set():
            link = self.link
            if link is None:
                self.stop.wait(0.01)
                continue
            try:
                msg = link.receive(0.05)
            except LinkError:
                self.stop.wait(0.01)
                continue
            if msg is not None:
                try:
                    link.send(msg.kind, msg.payload[::-1], timeout=5)
                except LinkError:
                    pass

    def close(self):
        self.stop.set()
        self.thread.join(2)
        if self.link is not None:
            self.link.close()


@dataclass
class Way:
    open: object  # () -> Transport (host side)
    close: object


@pytest.fixture(params=["pty", "tcp", "knitsim", "usb"])
def way(request):
    dev = EchoDevice()
    if request.param == "pty":
        ep = PtyEndpoint()
        dev.attach(ep.transport)
        yield Way(lambda: open_serial(ep.path), ep.close)
    elif request.param == "tcp":
        ep = TcpEndpoint()
        stop = threading.Event()

        def accept_loop():
            while not stop.is_set():
                try:
                    t = ep.accept(0.05)
                except LinkDisconnected:
                    return
                if t is not None:
                    dev.attach(t)

        th = threading.Thread(target=accept_loop, daemon=True)
        th.start()
        yield Way(lambda: open_serial(ep.url), ep.close)
        stop.set()
        th.join(2)
    elif request.param == "knitsim":
        url = serial_url.register("echo-test", dev.attach)
        yield Way(lambda: open_serial(url), None)
        serial_url.unregister("echo-test")
    else:
        backend = SimUsbBackend(dev.attach)
        yield Way(lambda: open_usb(0x1209, 0x4B53, backend=backend), None)
    dev.close()


PROBE = 0x30  # messages sent around the cut: some cross, and their echoes may come late


def _exchange(host, sizes):
    for i, size in enumerate(sizes):
        payload = os.urandom(size)
        host.send(0x40 + i % 8, payload, timeout=10)
        got = host.receive(10)
        while got is not None and got.kind == PROBE:
            got = host.receive(10)
        assert got is not None, f"no echo for message {i} ({size} bytes): {host.stats}"
        assert got.kind == 0x40 + i % 8 and got.payload == payload[::-1]


def test_same_link_test_over_every_transport(way):
    first = way.open()
    assert isinstance(first, Transport)
    host = ReliableLink(first)
    try:
        host.wait_ready(5)
        _exchange(host, [0, 1, 100, 1024, 1025, 5000, 20_000])
        first.close()  # the cable is pulled (host side)
        with pytest.raises(LinkDisconnected):
            for _ in range(100):
                host.send(PROBE, b"lost?", timeout=1)
                host.receive(0.05)
        host.detach()  # no thread waits on the old port now: it can be opened again at once
        host.reattach(way.open())
        _exchange(host, [10, 3000])
        assert host.stats.syncs >= 2 and host.stats.crc_errors == 0
    finally:
        host.close()
        if way.close:
            way.close()


def test_detach_releases_an_exclusive_port_at_once():
    with PtyEndpoint() as ep:
        dev = ReliableLink(ep.transport, initiator=False)
        host = ReliableLink(open_serial(ep.path))
        try:
            host.wait_ready(5)
            for _ in range(5):
                host.detach()
                with pytest.raises(LinkDisconnected, match="detached"):
                    host.send(0x40, b"x", timeout=1)
                assert host.reattach(open_serial(ep.path)) is True  # the lock was released
                host.send(0x40, b"ping", timeout=5)
                got = dev.receive(5)
                assert got is not None and got.payload == b"ping"
            host.detach()
            host.detach()  # twice is harmless
        finally:
            host.close()
            dev.close()


class _ClosedUnderUs:
    """A port object failing like pyserial's handlers when another thread closed them."""

    name = "socket://closed"

    def __init__(self, error: type[Exception]):
        self.error = error
        self.timeout = 0.0

    def read(self, n):
        raise self.error("'NoneType' object has no attribute 'recv'")

    def write(self, data):
        raise self.error("'NoneType' object has no attribute 'sendall'")

    def close(self):
        raise self.error("'NoneType' object has no attribute 'shutdown'")


@pytest.mark.parametrize("error", [AttributeError, TypeError])
def test_serial_transport_turns_a_concurrent_close_into_a_disconnect(error):
    from drivers.transports.serial_port import SerialTransport

    t = SerialTransport(_ClosedUnderUs(error))
    with pytest.raises(LinkDisconnected, match="read failed"):
        t.read(10, 0.01)
    with pytest.raises(LinkDisconnected, match="write failed"):
        t.write(b"x")
    t.close()  # closed already: nothing to report


def test_socket_port_closed_by_another_thread_only_disconnects():
    with TcpEndpoint() as ep:
        host = open_serial(ep.url)
        ep.accept(2)
        errors: list[BaseException] = []
        reading = threading.Event()

        def reader():
            try:
                while True:
                    reading.set()
                    host.read(10, 0.01)
            except BaseException as exc:  # noqa: BLE001 - the test inspects what came out
                errors.append(exc)

        th = threading.Thread(target=reader)
        th.start()
        reading.wait(2)
        host.close()
        th.join(5)
        assert not th.is_alive() and len(errors) == 1
        assert isinstance(errors[0], LinkDisconnected), repr(errors[0])


def test_pty_port_is_opened_exclusively():
    with PtyEndpoint() as ep:
        first = open_serial(ep.path)
        try:
            with pytest.raises(LinkDisconnected, match="cannot open"):
                open_serial(ep.path)
        finally:
            first.close()


def test_knitsim_url_errors_are_clear():
    with pytest.raises(LinkDisconnected, match="no in-process device named 'ghost'"):
        open_serial("knitsim://ghost")
    reg = Registry()
    with pytest.raises(ValueError, match="without '/'"):
        reg.register("a/b", lambda t: None)
    with pytest.raises(LinkError, match="no port given"):
        open_serial("")


def test_tcp_server_gone_is_a_disconnect():
    ep = TcpEndpoint()
    host = open_serial(ep.url)
    dev = ep.accept(2)
    dev.write(b"abc")
    got = b""
    for _ in range(20):
        got += host.read(10, 0.1)
        if len(got) >= 3:
            break
    assert got == b"abc"
    ep.close()
    with pytest.raises(LinkDisconnected):
        for _ in range(50):
            host.read(10, 0.05)
    host.close()


@dataclass
class FakePort:
    device: str
    description: str = ""
    hwid: str = ""
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None


def test_port_discovery_uses_the_injected_source():
    ports = [FakePort("/dev/ttyUSB1", "link box", vid=0x1209, pid=0x4B53),
             FakePort("/dev/ttyACM0", "printer", vid=0x2341, pid=0x0043)]
    assert [p.device for p in list_ports(lambda: ports)] == ["/dev/ttyACM0", "/dev/ttyUSB1"]
    found = find_ports(0x1209, 0x4B53, source=lambda: ports)
    assert [p.description for p in found] == ["link box"]
    assert find_ports(0xDEAD, source=lambda: ports) == []


def test_usb_open_fails_clearly_when_absent_or_unplugged():
    backend = SimUsbBackend(lambda t: None)
    with pytest.raises(LinkDisconnected, match="no USB device 1209:0001"):
        open_usb(0x1209, 0x0001, backend=backend)
    t = open_usb(0x1209, 0x4B53, backend=backend)
    backend.unplug()
    with pytest.raises(LinkDisconnected, match="unplugged"):
        t.write(b"x")


def test_usb_without_libusb_says_how_to_install_it(monkeypatch):
    import sys

    import usb.backend.libusb1

    from drivers.transports import usb_bulk

    monkeypatch.setitem(sys.modules, "libusb_package", None)  # import fails
    monkeypatch.setattr(usb.backend.libusb1, "get_backend", lambda *a, **k: None)
    with pytest.raises(LinkError, match=r"pip install 'knit-station\[usb\]'"):
        usb_bulk.open_usb(0x1209, 0x4B53)


def test_device_ends_are_transports_and_fail_when_closed():
    with PtyEndpoint() as ep:
        assert isinstance(ep.transport, Transport)
        ep.transport.close()
        with pytest.raises(LinkDisconnected):
            ep.transport.read(1, 0.01)
    with TcpEndpoint() as ep:
        host = open_serial(ep.url)
        dev = ep.accept(2)
        assert isinstance(dev, Transport)
        host.close()
        with pytest.raises(LinkDisconnected, match="closed the connection"):
            for _ in range(50):
                dev.read(10, 0.05)
