"""``MachineSession``: the host side of the machine protocol, over a reconnectable transport.

The session owns one initiator ``ReliableLink``; ``connect`` is a factory that opens a fresh
transport (``open_port(url)`` builds one), called again after every loss. Public calls are
synchronous and drive the link themselves (no thread of the session's own): messages the
device sends on its own (state, progress, fault events) are handled whenever a call waits, and
``poll``/``wait_finished`` wait on purpose. Every state change goes through the state machine
(``states.py``) and reaches the subscribers as an event (``events.py``).

Recovery: a ``LinkDisconnected``/``LinkTimeout`` (cable pulled, device rebooted, stalled) costs a
reconnect: ``RetryPolicy`` bounds the attempts and their backoff, then ``MachineGoneError``.
After a reconnect the device's STATUS_REPORT decides the state. An upload resumes from the offset
the device reports for the same name, size and SHA-256 (bytes it acknowledged), never earlier;
a commit whose reply was lost is sent again (the device treats a repeat as done), so a file is
committed once. A protocol version mismatch is raised at once, without retries.
"""

from __future__ import annotations

import hashlib
import logging
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from drivers.link import messages as m
from drivers.link.error_codes import ErrorCode, ErrorGroup, describe, group_of
from drivers.link.errors import (
    LinkDisconnected,
    LinkError,
    LinkTimeout,
    MessageFormatError,
    ProtocolVersionError,
)
from drivers.link.reliable import ReliableLink
from drivers.link.transport import Transport
from drivers.session import identity
from drivers.session.errors import (
    DeviceError,
    FileRejectedError,
    JobFaultError,
    MachineGoneError,
    SessionStateError,
)
from drivers.session.events import (
    JobFinished,
    KnitProgress,
    LinkLost,
    MachineFault,
    SessionEvent,
    UploadCommitted,
)
from drivers.session.lock import SessionLock
from drivers.session.names import check_file_name
from drivers.session.records import JobResult, MachineInfo, MachineStatus, UploadResult
from drivers.session.retry import RetryPolicy
from drivers.session.states import SessionState, StateMachine
from drivers.session.upload import MAX_LOSSES, Upload
from drivers.session.upload import RECOVERABLE as _RECOVERABLE
from planner.errors import InputError, MachineError
from planner.progress import Progress, no_progress

log = logging.getLogger("drivers.session")
S = SessionState
D = m.DeviceState

DEVICE_TO_SESSION = {D.IDLE: S.IDLE, D.UPLOADING: S.UPLOADING, D.READY: S.READY,
                     D.KNITTING: S.KNITTING, D.PAUSED: S.PAUSED, D.FINISHED: S.FINISHED,
                     D.FAULT: S.FAULT}
#: Seconds without any message while waiting for a job before the session asks for status.
TICKLE = 1.0
#: The largest course START can carry (a u32).
MAX_COURSE = 2**32 - 1
#: Requests the machine treats the same when repeated: re-sent after a malformed frame.
_REPEATABLE = frozenset({m.Hello, m.UploadBegin, m.UploadVerify, m.UploadCommit,
                         m.StatusRequest, m.Bye})
#: How an error message names each request.
_REQUESTS = {m.Hello: "identification", m.UploadBegin: "upload", m.UploadVerify: "verification",
             m.UploadCommit: "commit", m.Start: "start", m.Pause: "pause", m.Resume: "resume",
             m.Abort: "abort", m.Clear: "clear", m.StatusRequest: "status request",
             m.Bye: "goodbye"}


class MachineSession:
    """Host side of one machine; see the module docstring. Use as a context manager."""

    def __init__(self, connect: Callable[[], Transport], *,
                 on_event: Callable[[SessionEvent], None] | None = None,
                 retry: RetryPolicy | None = None, timeout: float = 5.0, port: str = "",
                 link_options: dict[str, Any] | None = None,
                 sleep: Callable[[float], None] = time.sleep, host_id: str | None = None,
                 token: str | None = None, take_over: bool = False):
        self._connect = connect
        # one host holds the machine (simulators.ownership): who we are, across reconnects
        self.host_id = host_id if host_id is not None else identity.host_id()
        self.token = token if token is not None else identity.read_token()
        self.take_over = take_over
        self._session_id = identity.new_session_id()
        self.port = port
        self.retry = retry or RetryPolicy()
        self.timeout = timeout
        self._link_options = {"window": 32, "max_payload": 4096, **(link_options or {})}
        self._sleep = sleep
        self._subscribers: list[Callable[[SessionEvent], None]] = []
        if on_event is not None:
            self._subscribers.append(on_event)
        self._sm = StateMachine(self._emit)
        self._lock = SessionLock()
        self._link: ReliableLink | None = None
        self._transport: Transport | None = None  # the one the link is on
        self.info: MachineInfo | None = None
        self._status: MachineStatus | None = None
        self._uploading = ""  # name of the upload this session is running
        self._fault: MachineFault | None = None
        self._file = ""
        self._job_course = 0  # last course the machine reported done in the current job
        self.reconnects = 0
        self._last_rx = time.monotonic()
        self._stray_error: m.Error | None = None  # an error reply to a request not waited for
        self.malformed = 0  # malformed frames the machine sent (counted, then resynchronised)
        self._malformed_pending = False

    # -- events and state --------------------------------------------------------------------
    @property
    def state(self) -> SessionState:
        return self._sm.state

    @property
    def history(self):
        """Every ``StateChanged`` so far, oldest first."""
        return list(self._sm.history)

    def subscribe(self, callback: Callable[[SessionEvent], None]) -> Callable[[], None]:
        """Add an event callback; returns a function that removes it again."""
        self._subscribers.append(callback)
        return lambda: self._subscribers.remove(callback)

    def _emit(self, event: SessionEvent) -> None:
        for callback in list(self._subscribers):
            try:
                callback(event)
            except Exception:  # noqa: BLE001 - a subscriber's bug must not break the machine link
                log.exception("session event subscriber %r failed on %r", callback, event)

    def _move(self, new: SessionState, reason: str = "") -> None:
        self._sm.transition(new, reason)

    # -- connection --------------------------------------------------------------------------
    def connect(self) -> MachineInfo:
        """Open the link, identify the machine and learn its state (retries per policy)."""
        with self._lock:
            if self._link is not None and self.state is not S.DISCONNECTED:
                assert self.info is not None
                return self.info
            self._reconnect("connect", first=True)
            assert self.info is not None
            return self.info

    def identify(self) -> MachineInfo:
        """The machine's identification (HELLO / IDENT), asked again over the open link."""
        with self._lock:
            self._require_link()
            return self._robust(self._hello)

    def _open(self) -> None:
        """One connection attempt: transport, link synchronisation, HELLO, status."""
        self._move(S.CONNECTING, f"opening {self.port or 'port'}")
        if self._link is not None:
            # release the broken port first: an exclusive port cannot be opened twice, and it
            # stays locked while the link's reader still waits on it
            self._link.detach()
        elif self._transport is not None:
            self._transport.close()
        self._transport = None
        try:
            transport = self._connect()
            self._transport = transport
        except MachineError:
            self._move(S.DISCONNECTED, "port did not open")
            raise
        except OSError as exc:
            self._move(S.DISCONNECTED, "port did not open")
            raise LinkDisconnected(f"cannot open {self.port or 'the port'}: {exc}") from None
        try:
            if self._link is None:
                self._link = ReliableLink(transport, initiator=True, accept_kinds=m.KINDS,
                                          dead_after=max(3 * self.timeout, 5.0),
                                          **self._link_options)
                self._link.wait_ready(self.timeout)
            else:
                kept = self._link.reattach(transport, self.timeout)
                log.info("session: link %s after reconnect",
                         "continued" if kept else "restarted (device lost its link state)")
            self._hello()
            self._move(S.IDENTIFIED, f"{self.info.model} firmware {self.info.firmware}")
            self._refresh_status()
        except ProtocolVersionError:
            self._drop_link()
            raise
        except BaseException as exc:
            self._move(S.DISCONNECTED, f"connection failed: {exc}")
            raise

    def _hello(self) -> MachineInfo:
        flags = m.HELLO_TAKE_OVER if self.take_over else 0
        ident = self._call(m.Hello(host=identity.host_description(), host_id=self.host_id,
                                   session=self._session_id, flags=flags, token=self.token),
                           m.Ident)
        self.take_over = False  # taken once; a reconnect of this session is its own anyway
        m.check_version(ident)
        self.info = MachineInfo(ident.model, ident.gauge, ident.needles, ident.firmware,
                                f"{ident.major}.{ident.minor}", ident.max_file)
        return self.info

    def _reconnect(self, reason: str, first: bool = False) -> None:
        """Reconnect under the retry policy; ``MachineGoneError`` when every attempt failed."""
        if not first:
            self.reconnects += 1
        if self.state is not S.DISCONNECTED:
            self._move(S.DISCONNECTED, reason)
        # a first connection is tried at once; a lost one only as often as the policy allows
        delays = ([0.0] if first else []) + list(self.retry.delays())
        last: Exception | None = None
        for attempt, delay in enumerate(delays):
            if delay:
                self._sleep(delay)
            if not first:
                self._emit(LinkLost(time.monotonic(), str(last or reason), attempt + 1))
            try:
                self._open()
                return
            except ProtocolVersionError:
                raise
            except (LinkError, MachineError) as exc:
                if isinstance(exc, DeviceError):
                    raise
                last = exc
                log.info("session: connection attempt %d failed: %s", attempt + 1, exc)
        where = self.port or "the port"
        tried = f"{len(delays)} connection attempts failed (last: {last})" if delays else \
            f"the link was lost ({reason}) and the retry policy allows no reconnect"
        if self.state is not S.DISCONNECTED:
            self._move(S.DISCONNECTED, "machine gone")
        raise MachineGoneError(f"the machine at {where} is gone: {tried}; check the cable, "
                               "the port and that the machine is switched on")

    def _robust(self, fn: Callable[[], Any]) -> Any:
        """Run ``fn``; after a link loss reconnect and run it again (bounded)."""
        for _ in range(MAX_LOSSES):
            try:
                return fn()
            except _RECOVERABLE as exc:
                log.info("session: link lost (%s); reconnecting", exc)
                self._reconnect(f"link lost: {exc}")
        raise MachineGoneError(f"the link to {self.port or 'the machine'} broke {MAX_LOSSES} "
                               "times during one operation; the line is too poor to use")

    def _require_link(self) -> ReliableLink:
        if self._link is None or self.state is S.DISCONNECTED:
            raise SessionStateError("not connected to the machine; call connect() first")
        return self._link

    def _drop_link(self) -> None:
        if self._link is not None:
            self._link.close()
        self._link = None
        self._transport = None
        if self.state is not S.DISCONNECTED:
            self._move(S.DISCONNECTED, "link closed")

    # -- messages ----------------------------------------------------------------------------
    def _send(self, msg: Any) -> None:
        assert self._link is not None
        m.send_message(self._link, msg, timeout=self.timeout)

    def _call(self, msg: Any, expect: type) -> Any:
        """Send a request and wait for its reply, handling every other message meanwhile."""
        self._send(msg)
        return self._await(msg, expect)

    def _await(self, msg: Any, expect: type) -> Any:
        """Wait for the reply of type ``expect`` to the request ``msg`` (already sent). If a
        malformed frame arrives meanwhile it may have been the reply: a request that is safe to
        repeat is sent again (the resync), any other waits for its state to show."""
        deadline = time.monotonic() + self.timeout
        while True:
            got = self._receive(min(0.1, max(0.0, deadline - time.monotonic())))
            if got is None and type(msg) in _REPEATABLE and self.take_malformed():
                self._send(msg)
                deadline = time.monotonic() + self.timeout
                continue
            if got is None:
                if time.monotonic() >= deadline:
                    raise LinkTimeout(f"no reply to {type(msg).__name__} within "
                                      f"{self.timeout:g}s; the machine stopped answering")
                continue
            if isinstance(got, expect):
                return got
            if isinstance(got, m.Error) and got.request == msg.KIND:
                raise self._device_error(got, msg)
            if isinstance(got, m.Rejected) and got.kind == msg.KIND:
                raise DeviceError(f"the machine rejected {type(msg).__name__}: {got.text}",
                                  code=got.code)
            self._on_message(got)

    def _receive(self, timeout: float) -> Any:
        """The next message, or None; a malformed one is counted and dropped (never raised:
        one bad frame from the device must not end an upload or a job)."""
        assert self._link is not None
        try:
            got = m.receive_message(self._link, timeout)
        except MessageFormatError as exc:
            self.malformed += 1
            self._malformed_pending = True
            self._last_rx = time.monotonic()
            log.warning("session: malformed frame from the machine (%s); resynchronising", exc)
            return None
        if got is not None:
            self._last_rx = time.monotonic()
        return got

    def take_malformed(self) -> bool:
        """True (once) if a malformed frame arrived since the last call: the caller asks the
        machine again for what it may have missed (the upload offset, a reply)."""
        pending, self._malformed_pending = self._malformed_pending, False
        return pending

    def _device_error(self, err: m.Error, msg: Any) -> MachineError:
        name = getattr(msg, "name", "")
        what = _REQUESTS.get(type(msg), type(msg).__name__) + (f" of {name}" if name else "")
        text = f"the machine refused the {what}: {err.describe()}"
        if group_of(err.code) is ErrorGroup.FILE:
            return FileRejectedError(text, code=err.code)
        return DeviceError(text, code=err.code)

    def _on_message(self, msg: Any) -> None:
        """A message that is not the reply being waited for: an event or a late reply."""
        now = time.monotonic()
        if isinstance(msg, m.StateEvent):
            self._follow(D(msg.state), "machine reported it")
        elif isinstance(msg, m.ProgressEvent):
            self._job_course = msg.course
            carriers = tuple(str(c) for c in msg.carriers)
            self._emit(KnitProgress(now, self._file, msg.course, msg.courses, msg.passes,
                                    carriers))
            st = self._status
            if st is not None:
                self._status = replace(st, course=msg.course, courses=msg.courses,
                                       pass_=msg.passes, carriers=carriers)
        elif isinstance(msg, m.FaultEvent):
            self._fault = MachineFault(now, msg.code, msg.reason, msg.course)
            self._emit(self._fault)
        elif isinstance(msg, m.StatusReport):
            self._take_status(msg)
        elif isinstance(msg, m.Error):
            self._stray_error = msg
            log.warning("session: machine error for request 0x%02X: %s", msg.request,
                        msg.describe())
        else:
            log.debug("session: ignoring %r", msg)

    def _follow(self, device_state: m.DeviceState, reason: str) -> None:
        """Move to the state the device reports (an upload in progress stays ``uploading``)."""
        if self.state in (S.DISCONNECTED, S.CONNECTING):
            return  # an event from before this connection: the status report decides
        new = DEVICE_TO_SESSION[device_state]
        if self._uploading and new in (S.IDLE, S.READY, S.FINISHED, S.FAULT, S.UPLOADING):
            new = S.UPLOADING
        elif new is S.UPLOADING:
            new = S.READY if self._status is not None and self._status.file else S.IDLE
        old = self.state
        try:
            self._move(new, reason)
        except SessionStateError as exc:
            log.warning("session: %s", exc)
            return
        if new is S.FINISHED and old is not S.FINISHED:
            courses = self._status.courses if self._status else 0
            self._emit(JobFinished(time.monotonic(), self._file, courses))

    def _take_status(self, rep: m.StatusReport) -> MachineStatus:
        fault = self._fault
        reason = course = None
        if rep.fault:
            if fault is not None and fault.code == rep.fault:
                reason, course = fault.reason, fault.course
            else:
                reason = rep.fault_reason or describe(rep.fault)
                course = rep.fault_course or rep.course + 1
        self._status = MachineStatus(
            D(rep.state).name.lower(), rep.file, rep.course, rep.courses, rep.passes,
            tuple(str(c) for c in rep.carriers), rep.upload_offset, rep.fault,
            reason or "", course or 0, rep.sha256.hex() if any(rep.sha256) else "")
        if rep.file:
            self._file = rep.file
        return self._status

    def _refresh_status(self) -> MachineStatus:
        rep = self._call(m.StatusRequest(), m.StatusReport)
        st = self._take_status(rep)
        self._follow(D(rep.state), "status report")
        return st

    # -- status ------------------------------------------------------------------------------
    def status(self) -> MachineStatus:
        """Ask the machine for its state now."""
        with self._lock:
            self._require_link()
            return self._robust(self._refresh_status)

    def stats(self) -> dict[str, float | int | bool]:
        """Link-health counters: bytes, frames, retransmits, CRC errors, RTT, reconnects."""
        if self._link is None:
            return {"reconnects": self.reconnects}
        s = self._link.stats
        return {
            "bytes_out": s.bytes_out, "bytes_in": s.bytes_in,
            "frames_out": s.frames_out, "frames_in": s.frames_in,
            "retransmits": s.retransmits, "timeouts": s.timeouts,
            "crc_errors": s.crc_errors, "frame_errors": s.frame_errors,
            "fec_corrected": s.fec_corrected, "fec_active": s.fec_active,
            "rtt_ms": round(1000 * s.srtt, 2) if s.srtt is not None else 0.0,
            "rto_ms": round(1000 * s.rto, 2), "resets": s.resets,
            "reconnects": self.reconnects,
        }

    def poll(self, timeout: float = 0.1) -> None:
        """Handle whatever the machine sent within ``timeout`` (events reach subscribers)."""
        with self._lock:
            self._require_link()

            def once() -> None:
                got = self._receive(timeout)
                if got is not None:
                    self._on_message(got)

            self._robust(once)

    # -- upload ------------------------------------------------------------------------------
    def upload(self, name: str, data: bytes, progress: Progress = no_progress, *,
               deadline: float | None = None) -> UploadResult:
        """Send ``data`` as ``name``; returns once the machine verified and committed it.

        Resumes from the machine's acknowledged offset after each reconnect (gives up after
        ``MAX_STALLS`` failures in a row without progress, or after ``deadline`` seconds in
        all, default ``default_deadline(len(data))``); raises
        ``FileRejectedError`` when the machine refuses the file as a program, ``UploadError``
        when its verification does not match, ``MachineGoneError`` when it is unreachable.
        """
        check_file_name(name)  # before any byte: the machine would refuse it anyway
        with self._lock:
            self._require_link()
            self._sm.require({S.IDLE, S.READY, S.FINISHED, S.FAULT, S.UPLOADING}, "upload",
                             "abort the running job first")
            digest = hashlib.sha256(data).digest()
            self._uploading = name
            self._move(S.UPLOADING, f"sending {name} ({len(data)} bytes)")
            job = Upload(self, name, data, digest, progress, deadline)
            try:
                result = job.run()
            except BaseException:
                self._uploading = ""
                if self.state is S.UPLOADING:
                    self._move(S.IDLE, "upload failed")
                raise
            self._uploading = ""
            self._file = name
            self._move(S.READY, f"{name} committed")
            self._emit(UploadCommitted(time.monotonic(), name, result.size, result.sha256))
            return result

    # -- job control -------------------------------------------------------------------------
    def start(self, name: str = "", from_course: int = 0) -> None:
        """Knit ``name`` (default: the file last committed or selected) from a course."""
        if name:
            check_file_name(name)
        if from_course > MAX_COURSE:  # START carries it as a u32
            raise InputError(f"from course {from_course} is past the largest course the "
                             f"machine can be asked for ({MAX_COURSE})")
        with self._lock:
            self._require_link()
            self._sm.require({S.READY, S.FINISHED, S.FAULT, S.IDLE}, "start",
                             "pause/abort the running job or upload a file first")
            name = name or self._file
            if not name:
                raise SessionStateError("cannot start: no file on the machine is selected; "
                                        "upload one first or name it")
            self._file = name
            self._fault = None
            self._job_course = max(0, from_course - 1)
            self._control(m.Start(name, max(1, from_course)), {S.KNITTING, S.FINISHED})

    def pause(self) -> None:
        with self._lock:
            self._require_link()
            self._sm.require({S.KNITTING}, "pause")
            self._control(m.Pause(), {S.PAUSED, S.FINISHED, S.FAULT})

    def resume(self) -> None:
        with self._lock:
            self._require_link()
            self._sm.require({S.PAUSED}, "resume")
            self._control(m.Resume(), {S.KNITTING, S.FINISHED, S.FAULT})

    def abort(self) -> None:
        with self._lock:
            self._require_link()
            self._sm.require({S.KNITTING, S.PAUSED, S.FAULT, S.FINISHED}, "abort")
            self._control(m.Abort(), {S.READY, S.IDLE})

    def clear(self) -> None:
        """The operator cleared a jam at the machine (the job stays stopped; start it again
        from the course the machine reports)."""
        with self._lock:
            self._require_link()
            self._call(m.Clear(), m.Ok)

    def _control(self, msg: Any, done: set[SessionState]) -> None:
        """Send a job-control request; after a lost link, the machine's state says if it
        already happened (so it is never done twice)."""
        for _ in range(MAX_LOSSES):
            try:
                self._call(msg, m.Ok)
                if self.state not in done:
                    self._refresh_status()
                return
            except _RECOVERABLE as exc:
                self._reconnect(f"link lost: {exc}")
                if self.state in done:
                    return
        raise MachineGoneError(f"the link broke {MAX_LOSSES} times sending "
                               f"{type(msg).__name__}")

    def wait_finished(self, timeout: float | None = None,
                      progress: Progress = no_progress) -> JobResult:
        """Follow the job until it finishes; ``JobFaultError`` (with ``course``) on a fault."""
        deadline = None if timeout is None else time.monotonic() + timeout

        def on_event(ev: SessionEvent) -> None:
            if isinstance(ev, KnitProgress) and ev.courses:
                progress("knit", ev.course / ev.courses, f"course {ev.course} of {ev.courses}"
                         f", pass {ev.pass_}, carriers {' '.join(ev.carriers) or '-'}")

        unsubscribe = self.subscribe(on_event)
        started = self.state in (S.KNITTING, S.PAUSED)
        try:
            while True:
                with self._lock:  # taken per step, so other threads may ask for status
                    self._require_link()
                    state = self.state
                    if state is S.FINISHED:
                        st = self._status
                        return JobResult(self._file, st.courses if st else 0)
                    if state is S.FAULT:
                        raise self._fault_error()
                    if state in (S.IDLE, S.READY) and started:
                        raise self._lost_job_error(state)
                    if state not in (S.KNITTING, S.PAUSED):
                        raise SessionStateError(f"no job is running (the machine is {state})")
                    started = True
                    if deadline is not None and time.monotonic() >= deadline:
                        raise MachineError(f"the job did not finish within {timeout:g}s "
                                           f"(machine {state})")
                    self._robust(self._wait_step)
                self._lock.yield_to_waiters()  # a status call from another thread goes first
        finally:
            unsubscribe()

    def _wait_step(self) -> None:
        got = self._receive(0.1)
        if got is not None:
            self._on_message(got)
        elif time.monotonic() - self._last_rx > TICKLE:
            self._refresh_status()  # tickle: a quiet machine must prove it is alive

    def _lost_job_error(self, state: SessionState) -> JobFaultError:
        """The job is gone although it never finished: restarted or aborted at the machine."""
        course = self._job_course + 1
        if self._status is not None and self._status.fault_code == ErrorCode.REBOOTED:
            return JobFaultError(f"the machine restarted during course {course} of "
                                 f"{self._file} and lost the job; restart it from course "
                                 f"{course} once the fabric is checked",
                                 code=ErrorCode.REBOOTED, course=course)
        return JobFaultError(f"the job on {self._file} ended without finishing after course "
                             f"{course - 1}: the machine is {state} (aborted at the machine)",
                             code=ErrorCode.ABORTED, course=course)

    def _fault_error(self) -> JobFaultError:
        f = self._fault
        if f is None:
            st = self._refresh_status()
            return JobFaultError(f"the machine stopped at course {st.fault_course}: "
                                 f"{st.fault_reason}", code=st.fault_code,
                                 course=st.fault_course)
        return JobFaultError(f"the machine stopped at course {f.course}: {f.reason} "
                             f"({describe(f.code)})", code=f.code, course=f.course)

    # -- closing -----------------------------------------------------------------------------
    def close(self) -> None:
        """Closing round trip (BYE → every pending event → BYE_ACK), then close the link."""
        with self._lock:
            if self._link is None:
                return
            try:
                if self.state is not S.DISCONNECTED:
                    self._call(m.Bye(), m.ByeAck)
            except LinkError as exc:
                log.info("session: closing round trip failed: %s", exc)
            finally:
                self._drop_link()

    def __enter__(self) -> MachineSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
