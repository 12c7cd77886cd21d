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
#: Link losses one upload may survive in all (each loss has its own retry budget).
MAX_LOSSES = 64
RECOVERABLE = (LinkDisconnected, LinkTimeout)


class _Resync(Exception):
    """The machine holds fewer bytes than were sent: ask for its offset again."""


class Upload:
    """One upload: begin → chunks from the device's offset → verify → commit, resumable."""

    def __init__(self, session: MachineSession, name: str, data: bytes, digest: bytes,
                 progress: Progress):
        self.s = session
        self.name = name
        self.data = data
        self.digest = digest
        self.progress = progress
        self.resumes = 0
        self.committing = False
        self.acked = 0

    def run(self) -> UploadResult:
        s = self.s
        for _ in range(MAX_LOSSES):
            try:
                return self._attempt()
            except _Resync as exc:
                log.info("session: upload of %s resynchronised: %s", self.name, exc)
                continue
            except RECOVERABLE as exc:
                log.info("session: upload of %s interrupted at %d bytes (%s)", self.name,
                         self.acked, exc)
                s._reconnect(f"link lost: {exc}")
                s._move(SessionState.UPLOADING, f"resuming {self.name}")
                self.resumes += 1
        raise MachineGoneError(f"the link broke {MAX_LOSSES} times during the upload of "
                               f"{self.name}")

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
        self.committing = True  # from here a reconnect re-sends the commit, not the data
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
        err = self.s._stray_error
        if err is None:
            return
        self.s._stray_error = None
        if err.code == ErrorCode.OFFSET_GAP:
            raise _Resync(f"the machine lost bytes ({err.text})")
        raise UploadError(f"{self.name}: the machine refused a chunk: {err.describe()}")
