"""The device end of the link: serves ``SimulatedMachine`` over any ``Transport``, connection
after connection, with the fault plan applied.

``DeviceLoop`` runs one thread. It takes connections from ``attach(transport)`` (an endpoint's
accept loop, or ``connect_in_process`` for tests), wraps each in the fault injectors, keeps one
responder ``ReliableLink`` across reconnects (``reattach``: frames in flight survive a pulled
cable), answers every request with its reply (``drivers.link.messages``), ticks the machine and
sends its events. Events raised while no host is attached wait in a queue (bounded) and go out
after the next connection, so a host that reconnects still hears about a fault.

Fault plan (``simulators.faults``): byte rates and ``disconnect_every`` act on each connection
through ``FaultyTransport``; ``stall_at`` makes the device stop reading for ``stall_seconds``
once; ``reboot_at`` power-cycles the machine once (the job is lost, the link starts over, bytes
already acknowledged stay); the course faults (yarn break, jam, dropped stitch, yarn out,
door open: ``simulators.shop_faults``) are handed to the machine; ``bad_frames_every``
sends malformed frames (a short REJECT, a truncated STATUS_REPORT) every so many bytes.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from drivers.link import messages as m
from drivers.link.control import PROTOCOL_VERSION
from drivers.link.error_codes import ErrorCode
from drivers.link.errors import LinkError, LinkTimeout, MessageFormatError
from drivers.link.reliable import ReliableLink
from drivers.link.transport import FaultyTransport, Transport, transport_pair
from simulators.connection import PendingConnection
from simulators.faults import FaultPlan
from simulators.machine import CourseDone, JobDone, JobFault, Refused, SimulatedMachine
from simulators.ownership import DEAD_AFTER, Ownership
from simulators.shop_faults import ShopFaults

log = logging.getLogger("simulators.device")

STATE_CODES = {
    "idle": m.DeviceState.IDLE, "ready": m.DeviceState.READY,
    "knitting": m.DeviceState.KNITTING, "paused": m.DeviceState.PAUSED,
    "finished": m.DeviceState.FINISHED, "fault": m.DeviceState.FAULT,
}
PENDING_EVENTS = 1024
MAX_PENDING = 8  # connections waiting for their SYNC at once


@dataclass
class _Guest:
    """A connection from a host that does not hold the machine (read-only)."""

    link: ReliableLink
    transport: Transport
    identified: bool = False


def _carrier_codes(carriers: tuple[str, ...]) -> tuple[int, ...]:
    return tuple(int(c) for c in carriers if c.isdigit() and int(c) < 256)


class _Meter:
    """Counts bytes the device reads (all connections) and fires the one-shot stall / reboot."""

    def __init__(self, inner: Transport, loop: DeviceLoop):
        self.inner = inner
        self.loop = loop

    def write(self, data: bytes) -> None:
        self.inner.write(data)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        left = self.loop._stall_until - time.monotonic()
        if left > 0:  # a hung device neither reads nor acknowledges
            time.sleep(min(left, max(timeout, 0.01)))
            return b""
        data = self.inner.read(max_bytes, timeout)
        if data:
            self.loop._count_in(len(data))
        return data

    def close(self) -> None:
        self.inner.close()


class DeviceLoop:
    """One simulated device: a machine, a fault plan and the responder side of the link."""

    def __init__(self, machine: SimulatedMachine, faults: FaultPlan | None = None, *,
                 version: tuple[int, int] = PROTOCOL_VERSION, max_payload: int = 4096,
                 window: int = 32, poll: float = 0.002,
                 on_drop: Callable[[], None] | None = None, token: str = "",
                 dead_after: float = DEAD_AFTER):
        self.machine = machine
        self.ownership = Ownership(token=token, dead_after=dead_after)
        self._pending: list[PendingConnection] = []  # new connections before their SYNC
        self._guests: list[_Guest] = []  # read-only connections of other hosts
        self.on_drop = on_drop  # called when a connection ends (a pty offers the next one)
        self.faults = faults or FaultPlan()
        shop = self.faults.shop_faults()
        if shop != ShopFaults():  # the plan's course faults (else the machine keeps its own)
            machine.shop = shop
        self.version = version
        self.max_payload = max_payload
        self.window = window
        self.poll = poll
        self.bytes_in = 0
        self.connections = 0
        self.reboots = 0
        self._next_bad = self.faults.bad_frames_every or 0  # bytes in at the next bad frames
        self._bad_due = 0  # malformed frame pairs to send
        self.bad_frames_sent = 0
        self._stall_pending = self.faults.stall_at is not None
        self._reboot_pending = self.faults.reboot_at is not None
        self._stall_until = 0.0
        self._reboot_now = False
        self._incoming: queue.Queue[Transport] = queue.Queue()
        self._link: ReliableLink | None = None
        self._transport: Transport | None = None
        self._identified = False
        self._uploading = ""
        self._verified: set[str] = set()  # uploads whose VERIFY matched: COMMIT may follow
        self._events: deque[m.AppMessage] = deque(maxlen=PENDING_EVENTS)
        self._last_state = machine.state
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> DeviceLoop:
        self._thread = threading.Thread(target=self._run, name="knit-sim-device", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        if self._link is not None:
            self._link.close()
        for g in list(self._guests):
            self._drop_guest(g)
        for p in self._pending:
            p.transport.close()

    def attach(self, transport: Transport) -> None:
        """Hand the device a new connection. It is served once its SYNC says who calls: the
        host being served (it continues on its link), or another (``simulators.ownership``)."""
        self._incoming.put(transport)

    def connect_in_process(self) -> Transport:
        """A fresh in-memory connection: the host end is returned, the device end attached."""
        host, device = transport_pair(capacity=1 << 20)
        self.attach(device)
        return host

    # -- byte-count faults -------------------------------------------------------------------
    def _count_in(self, n: int) -> None:
        self.bytes_in += n
        f = self.faults
        if self._stall_pending and self.bytes_in >= (f.stall_at or 0):
            self._stall_pending = False
            self._stall_until = time.monotonic() + f.stall_seconds
            log.info("fault: stall for %.2fs after %d bytes", f.stall_seconds, self.bytes_in)
        while self._next_bad and self.bytes_in >= self._next_bad:
            self._next_bad += f.bad_frames_every or 0
            self._bad_due += 1
        if self._reboot_pending and self.bytes_in >= (f.reboot_at or 0):
            self._reboot_pending = False
            self._reboot_now = True

    def _wrap(self, transport: Transport) -> Transport:
        f = self.faults
        inner = transport
        cut = f.disconnect_every
        if cut is not None and f.disconnects is not None and self.connections > f.disconnects:
            cut = None  # the planned number of cuts is used up
        if f.corrupt or f.drop or cut is not None:
            inner = FaultyTransport(transport, corrupt_rate=f.corrupt, drop_rate=f.drop,
                                    disconnect_every=cut, seed=f.seed + self.connections)
        return _Meter(inner, self)

    # -- main loop ---------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            self._take_connection(0.0 if self._transport is not None or self._pending
                                  or self._guests else 0.02)
            self._sort_pending()
            self._serve_guests()
            if self._reboot_now:
                self._reboot()
            link = self._link if self._transport is not None else None
            if link is None:
                self._tick()
                time.sleep(self.poll)
                continue
            try:
                msg = link.receive(self.poll)
                if msg is not None:
                    self._handle(link, msg.kind, msg.payload)
                self._tick()
                self._flush_events(link)
                self._send_bad_frames(link)
            except LinkError as exc:
                log.info("device: connection lost (%s)", exc)
                self._drop_connection()

    def _take_connection(self, timeout: float) -> None:
        try:
            transport = self._incoming.get(timeout=timeout) if timeout else \
                self._incoming.get_nowait()
        except queue.Empty:
            return
        self.connections += 1
        self._pending.append(PendingConnection(self._wrap(transport)))
        if len(self._pending) > MAX_PENDING:  # callers that never synchronise
            self._pending.pop(0).transport.close()

    def _sort_pending(self) -> None:
        """Each new connection whose SYNC arrived: the served host's link continues on it,
        anyone else gets a link of its own (read-only until its HELLO may take the machine)."""
        for p in list(self._pending):
            try:
                if not p.poll():
                    continue
            except LinkError:
                self._pending.remove(p)
                continue
            self._pending.remove(p)
            transport = p.replay()
            if self._link is not None and p.link_id == self._link.peer_id:
                if self._transport is not None:  # the old connection is dead, it just
                    self._transport.close()  # did not know yet (a half-open socket)
                self._link.reattach(transport)
                self._transport = transport
            else:
                self._guests.append(_Guest(self._new_link(transport), transport))

    def _new_link(self, transport: Transport) -> ReliableLink:
        return ReliableLink(transport, initiator=False, accept_kinds=m.KINDS,
                            max_payload=self.max_payload, window=self.window,
                            version=self.version, poll=self.poll)

    def _serve_guests(self) -> None:
        for g in list(self._guests):
            try:
                msg = g.link.receive(0.0)
                if msg is not None:
                    self._guest_request(g, msg.kind, msg.payload)
            except LinkError as exc:
                log.info("device: guest connection lost (%s)", exc)
                self._drop_guest(g)

    def _drop_guest(self, g: _Guest) -> None:
        if g in self._guests:
            self._guests.remove(g)
        g.link.close()

    def _guest_request(self, g: _Guest, kind: int, payload: bytes) -> None:
        """A request on another host's connection: HELLO may take the machine (then this
        connection is the one served); else STATUS and BYE are answered, the rest is BUSY."""
        try:
            msg = m.decode(kind, payload)
        except MessageFormatError as exc:
            self._reply(g.link, m.error_for(exc, kind))
            return
        if isinstance(msg, m.Hello):
            if not self._hello_allowed(g.link, msg):
                return
            g.identified = True
            if self.ownership.claim(msg, live=self._transport is not None):
                self._promote(g)
            self._reply(g.link, self._ident())
        elif not g.identified and not isinstance(msg, m.Rejected):
            self._reply(g.link, m.Error(ErrorCode.NOT_IDENTIFIED, kind, "send HELLO first"))
        elif isinstance(msg, m.StatusRequest):
            self._reply(g.link, self._status(msg))
        elif isinstance(msg, m.Bye):
            self._reply(g.link, m.ByeAck())
        elif not isinstance(msg, m.Rejected):
            self._reply(g.link, m.Error(ErrorCode.BUSY, kind, self.ownership.busy_text()))

    def _promote(self, g: _Guest) -> None:
        """The guest's host takes the machine: its connection becomes the one served."""
        self._guests.remove(g)
        if self._link is not None:
            self._link.close()  # the previous holder's link (it gets BUSY if it comes back)
        self._link, self._transport, self._identified = g.link, g.transport, True
        log.info("device: the machine is now held by %s", self.ownership.holder)

    def _hello_allowed(self, link: ReliableLink, hello: m.Hello) -> bool:
        if self.ownership.authorised(hello):
            return True
        self._reply(link, m.Error(ErrorCode.NOT_AUTHORISED, hello.KIND,
                                  "this machine listens beyond loopback and needs its shared "
                                  "token in the HELLO: set KNIT_STATION_TOKEN (or --token-file)"
                                  " to the token knit-sim was started with"))
        return False

    def _ident(self) -> m.Ident:
        p = self.machine.profile
        return m.Ident(self.version[0], self.version[1], p.model, p.gauge, p.needles,
                       self.machine.firmware, self.machine.files.capacity)

    def _drop_connection(self) -> None:
        if self._transport is not None:
            self._transport.close()
        self._transport = None
        if self.on_drop is not None and self._incoming.empty():
            self.on_drop()

    def _send_bad_frames(self, link: ReliableLink) -> None:
        """Fault ``bad_frames_every``: a REJECT with a 2-byte payload (shorter than its 5-byte
        header) and a STATUS_REPORT cut after its state byte."""
        while self._bad_due:
            self._bad_due -= 1
            link.send_reject_payload(b"\x01\x01")
            link.send(m.StatusReport.KIND, b"\x01", timeout=2.0)
            self.bad_frames_sent += 2

    def _reboot(self) -> None:
        """Power cycle: machine job lost, link state lost (the host sees a RESET)."""
        self._reboot_now = False
        self.ownership.release()
        self.reboots += 1
        log.info("fault: reboot after %d bytes", self.bytes_in)
        self.machine.reboot()
        self._uploading = ""
        self._events.clear()
        self._last_state = self.machine.state
        if self._link is not None:
            self._link.close()
        self._link = None
        self._transport = None
        self._identified = False
        if self.on_drop is not None and self._incoming.empty():
            self.on_drop()

    # -- events ------------------------------------------------------------------------------
    def _tick(self) -> None:
        for ev in self.machine.tick():
            if isinstance(ev, CourseDone):
                self._events.append(m.ProgressEvent(ev.course, ev.courses, ev.pass_,
                                                    _carrier_codes(ev.carriers)))
            elif isinstance(ev, JobFault):
                self._events.append(m.FaultEvent(int(ev.code), ev.course, ev.reason))
            elif isinstance(ev, JobDone):
                pass  # the FINISHED state event below says it
        self._note_state()

    def _note_state(self) -> None:
        state = self._device_state()
        if state != self._last_state:
            self._events.append(m.StateEvent(STATE_CODES[state], STATE_CODES[self._last_state]))
            self._last_state = state

    def _device_state(self) -> str:
        return self.machine.state

    def _flush_events(self, link: ReliableLink, patience: float = 0.05) -> None:
        while self._events:
            try:
                m.send_message(link, self._events[0], timeout=patience)
            except LinkTimeout:
                return  # send window full (slow line): the events wait for the next round
            self._events.popleft()

    # -- requests ----------------------------------------------------------------------------
    def _handle(self, link: ReliableLink, kind: int, payload: bytes) -> None:
        try:
            msg = m.decode(kind, payload)
        except MessageFormatError as exc:
            self._reply(link, m.error_for(exc, kind))
            return
        if isinstance(msg, m.Rejected):
            log.info("device: host rejected kind 0x%02X: %s", msg.kind, msg.text)
            return
        self.ownership.heard()
        if isinstance(msg, m.Hello):
            if not self._hello_allowed(link, msg):
                self._identified = False
                return
            self._identified = True
            self.ownership.claim(msg, live=False)  # the host served continues (same link id)
            self._reply(link, self._ident())
            return
        if not self._identified:
            self._reply(link, m.Error(ErrorCode.NOT_IDENTIFIED, kind, "send HELLO first"))
            return
        handler = self._handlers().get(type(msg))
        if handler is None:
            self._reply(link, m.Error(ErrorCode.UNKNOWN_TYPE, kind,
                                      f"{type(msg).__name__} is not a request"))
            return
        try:
            reply = handler(msg)
        except Refused as exc:
            reply = m.Error(int(exc.code), kind, str(exc))
        if reply is not None:
            self._note_state()  # a state change caused by the request goes out before its reply
            self._flush_events(link, patience=2.0)
            self._reply(link, reply)

    def _reply(self, link: ReliableLink, msg: m.AppMessage) -> None:
        m.send_message(link, msg, timeout=2.0)

    def _handlers(self) -> dict[type, Callable]:
        return {
            m.StatusRequest: self._status,
            m.UploadBegin: self._begin,
            m.UploadChunk: self._chunk,
            m.UploadVerify: self._verify,
            m.UploadCommit: self._commit,
            m.Start: lambda msg: self._ok(msg, self.machine.start, msg.name,
                                          max(0, msg.from_course)),
            m.Pause: lambda msg: self._ok(msg, self.machine.pause),
            m.Resume: lambda msg: self._ok(msg, self.machine.resume),
            m.Abort: lambda msg: self._ok(msg, self.machine.abort),
            m.Clear: lambda msg: self._ok(msg, self.machine.clear),
            m.Bye: self._bye,
        }

    def _bye(self, msg: m.Bye) -> m.ByeAck:
        self.ownership.release()  # a host that says goodbye gives the machine up
        return m.ByeAck()

    def _ok(self, msg: m.AppMessage, fn: Callable, *args: object) -> m.Ok:
        fn(*args)
        return m.Ok(msg.KIND)

    def _status(self, msg: m.StatusRequest) -> m.StatusReport:
        st = self.machine.status()
        part = self.machine.files.partials.get(self._uploading)
        state = STATE_CODES[st.state]
        if part is not None and st.state in ("idle", "ready", "finished", "fault"):
            state = m.DeviceState.UPLOADING
        held = self.machine.files.files.get(st.file)
        digest = bytes.fromhex(held.sha256) if held is not None else bytes(32)
        return m.StatusReport(state, st.file, st.course, st.courses, st.pass_,
                              _carrier_codes(st.carriers), len(part.data) if part else 0,
                              st.fault_code, digest, st.fault_course, st.fault_reason[:1000])

    def _begin(self, msg: m.UploadBegin) -> m.UploadReady:
        offset = self.machine.begin_upload(msg.name, msg.size, msg.sha256.hex())
        if offset == 0:
            self._verified.discard(msg.name)  # a new upload under that name
        self._uploading = msg.name
        return m.UploadReady(msg.name, offset)

    def _chunk(self, msg: m.UploadChunk) -> m.AppMessage | None:
        name = self._uploading
        part = self.machine.files.partials.get(name)
        if part is None:
            return m.Error(ErrorCode.NO_UPLOAD, msg.KIND, "chunk without an UPLOAD_BEGIN")
        if msg.offset > len(part.data):
            return m.Error(ErrorCode.OFFSET_GAP, msg.KIND,
                           f"chunk at {msg.offset}, holding {len(part.data)} bytes")
        self.machine.write_chunk(name, msg.offset, msg.data)
        return None  # the link acknowledges chunks; no reply

    def _verify(self, msg: m.UploadVerify) -> m.VerifyReport:
        length, digest = self.machine.verify(msg.name)
        part = self.machine.files.partials.get(msg.name)
        if part is not None and length == part.size and digest == part.sha256:
            self._verified.add(msg.name)
        return m.VerifyReport(msg.name, length, bytes.fromhex(digest))

    def _commit(self, msg: m.UploadCommit) -> m.Ok:
        part = self.machine.files.partials.get(msg.name)
        done = self.machine.files.files.get(msg.name)
        if part is not None:
            if msg.name not in self._verified:
                raise Refused(f"{msg.name}: commit before a successful verify; send "
                              "UPLOAD_VERIFY first", code=ErrorCode.NOT_VERIFIED)
            digest = part.sha256
        elif done is not None:
            digest = done.sha256  # a repeated commit: idempotent
        else:
            raise Refused(f"{msg.name}: no upload to commit", code=ErrorCode.NO_UPLOAD)
        self.machine.commit(msg.name, digest)
        self._verified.discard(msg.name)
        if self._uploading == msg.name:
            self._uploading = ""
        return m.Ok(msg.KIND)
