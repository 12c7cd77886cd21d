"""One upload: begin → chunks from the machine's offset → verify → commit, resumable.

The machine answers ``UploadBegin`` with the offset it holds for the same name, size and
SHA-256, so after every reconnect the chunks continue from there (bytes it acknowledged are
never sent again, none it lacks is skipped). While chunks stream, a status poll every
``POLL_BYTES`` reports the machine's offset as progress. Once ``UploadCommit`` has been sent, a
reconnect re-sends only the commit (the machine treats a repeat as done), so the file is
committed once. ``Upload`` drives the session's private request helpers; it is part of
``MachineSession.upload`` and not used alone.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace
from typing import TYPE_CHECKING

from drivers.link import messages as m
from drivers.link.error_codes import ErrorCode
from drivers.link.errors import LinkDisconnected, LinkTimeout
from drivers.session.errors import MachineGoneError, UploadError
from drivers.session.events import UploadProgress
from drivers.session.records import UploadResult
from drivers.session.states import SessionState
from planner.progress import Progress

if TYPE_CHECKING:
    from drivers.session.session import MachineSession

log = logging.getLogger("drivers.session")
#: Bytes of chunks between two asynchronous status polls (progress from the machine's offset).
POLL_BYTES = 64 * 1024
#: Link losses (and resynchronisations) in a row *without progress* one upload survives: a
#: connection that moved the machine's offset resets the count, so a long file over a line
#: that drops every few kB still finishes; a line that moves nothing gives up soon.
MAX_STALLS = 16
#: Link losses one other operation (status, start, ...) may survive (each has its own retries).
MAX_LOSSES = 64
#: Overall time an upload may take, seconds, besides this per byte: an average of 500 B/s
#: (a line at 1 % byte loss and corruption, cut every 20 kB, still gives about 1.7 kB/s; a
#: line that moves nothing is caught by ``MAX_STALLS`` long before).
DEADLINE_BASE = 300.0
DEADLINE_PER_BYTE = 1 / 500
RECOVERABLE = (LinkDisconnected, LinkTimeout)


def default_deadline(size: int) -> float:
    """Seconds an upload of ``size`` bytes may take in all before it gives up."""
    return DEADLINE_BASE + size * DEADLINE_PER_BYTE


class _Resync(Exception):
    """The machine holds fewer bytes than were sent: ask for its offset again."""


class Upload:
    """One upload: begin → chunks from the device's offset → verify → commit, resumable."""

    def __init__(self, session: MachineSession, name: str, data: bytes, digest: bytes,
                 progress: Progress, deadline: float | None = None):
        self.s = session
        self.name = name
        self.data = data
        self.digest = digest
        self.progress = progress
        self.deadline = default_deadline(len(data)) if deadline is None else deadline
        self.resumes = 0
        self.resyncs = 0
        self.committing = False
        self.acked = 0

    def run(self) -> UploadResult:
        s = self.s
        t0 = time.monotonic()
        stalls, mark = 0, -1  # failures in a row without progress, offset at the last one
        malformed0 = s.malformed
        while True:
            try:
                return replace(self._attempt(), seconds=time.monotonic() - t0,
                               resyncs=self.resyncs, malformed=s.malformed - malformed0)
            except _Resync as exc:
                log.info("session: upload of %s resynchronised: %s", self.name, exc)
                self.resyncs += 1
                failure = f"resynchronisation ({exc})"
            except RECOVERABLE as exc:
                log.info("session: upload of %s interrupted at %d bytes (%s)", self.name,
                         self.acked, exc)
                failure = f"link loss ({exc})"
            stalls = 0 if self.acked > mark else stalls + 1
            mark = max(mark, self.acked)
            elapsed = time.monotonic() - t0
            if stalls >= MAX_STALLS:
                raise MachineGoneError(
                    f"the upload of {self.name} made no progress over {MAX_STALLS} connections "
                    f"in a row (stuck at {self.acked} of {len(self.data)} bytes; last: "
                    f"{failure}); the line is too poor to use")
            if elapsed > self.deadline:
                raise MachineGoneError(
                    f"the upload of {self.name} did not finish within {self.deadline:g} s "
                    f"({self.acked} of {len(self.data)} bytes, {self.resumes} resumes); "
                    "check the line, then send again (it resumes where it stopped)")
            if failure.startswith("link loss"):
                s._reconnect(f"link lost: {failure}")
                s._move(SessionState.UPLOADING, f"resuming {self.name}")
                self.resumes += 1

    def _report(self, offset: int, resumed: bool = False) -> None:
        self.acked = max(self.acked, offset) if not resumed else offset
        size = len(self.data)
        self.s._emit(UploadProgress(time.monotonic(), self.name, offset, size, resumed))
        self.progress("upload", offset / size if size else 1.0,
                      f"{self.name} {offset}/{size} bytes"
                      + (f" (resumed at {offset})" if resumed else ""))

    def _attempt(self) -> UploadResult:
        s, size = self.s, len(self.data)
        if not self.committing:
            ready = s._call(m.UploadBegin(self.name, size, self.digest), m.UploadReady)
            self._report(ready.offset, resumed=self.resumes > 0)
            self._send_from(ready.offset)
            report = s._call(m.UploadVerify(self.name), m.VerifyReport)
            if report.length != size or report.sha256 != self.digest:
                raise UploadError(
                    f"{self.name}: the machine holds {report.length} bytes with SHA-256 "
                    f"{report.sha256.hex()[:16]}…, the file has {size} bytes with "
                    f"{self.digest.hex()[:16]}…; send it again under a new name")
            self._report(size)
        if not self.committing:
            self.committing = True  # from here a reconnect re-sends the commit, not the data
            self.acked = size + 1  # reaching the commit is progress too
        s._call(m.UploadCommit(self.name), m.Ok)
        return UploadResult(self.name, size, self.digest.hex(), self.resumes)

    def _send_from(self, offset: int) -> None:
        s, data = self.s, self.data
        link = s._link
        assert link is not None
        chunk = link.payload_limit - m.CHUNK_OVERHEAD
        s._stray_error = None
        pos, since_poll = offset, 0
        self.polls = 0  # status polls sent whose report has not arrived
        while pos < len(data):
            part = data[pos:pos + chunk]
            s._send(m.UploadChunk(pos, part))
            pos += len(part)
            since_poll += len(part)
            if since_poll >= POLL_BYTES:
                since_poll = 0
                s._send(m.StatusRequest())
                self.polls += 1
            self._drain()
        # the acknowledged offset, as the machine counts it, before asking for verification:
        # the last of the status reports still to come is the answer to this final poll
        final = m.StatusRequest()
        s._send(final)
        for _ in range(self.polls + 1):
            rep = s._await(final, m.StatusReport)
        s._take_status(rep)
        self._check_stray()
        self._report(rep.upload_offset)
        if rep.upload_offset < len(data):
            raise _Resync(f"the machine holds {rep.upload_offset} of {len(data)} bytes "
                                   "after the last chunk; resuming")

    def _drain(self) -> None:
        """Handle replies and events that arrived (non-blocking): progress from status."""
        s = self.s
        while True:
            got = s._receive(0.0)
            if got is None:
                return
            if isinstance(got, m.StatusReport):
                self.polls -= 1
                s._take_status(got)
                self._report(got.upload_offset)
            else:
                s._on_message(got)
            self._check_stray()

    def _check_stray(self) -> None:
        if self.s.take_malformed():
            raise _Resync("a malformed frame came from the machine; asking for its offset")
        err = self.s._stray_error
        if err is None:
            return
        self.s._stray_error = None
        if err.code == ErrorCode.OFFSET_GAP:
            raise _Resync(f"the machine lost bytes ({err.text})")
        raise UploadError(f"{self.name}: the machine refused a chunk: {err.describe()}")
