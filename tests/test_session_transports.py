"""One session scenario over every transport: pty, TCP, the knitsim:// URL, the pyusb backend.

The scenario: identify, upload with the cable pulled once on the host side (the session must
reopen the port and resume from the machine's offset), verify and commit, knit to the end with
every course reported, close with the BYE round trip.
"""

from __future__ import annotations

import sys

import pytest

from drivers.link.transport import FaultyTransport
from drivers.session import (
    JobFinished,
    KnitProgress,
    MachineSession,
    RetryPolicy,
    SessionState,
    UploadProgress,
)
from simulators.samples import tube_program
from simulators.server import start_simulator

KINDS = ["tcp", "knitsim", "usb",
         pytest.param("pty", marks=pytest.mark.skipif(sys.platform == "win32",
                                                      reason="no ptys on Windows"))]


class PulledOnce:
    """Connect factory whose first connection breaks after ``after`` bytes (a pulled cable)."""

    def __init__(self, connect, after: int):
        self.connect = connect
        self.after = after
        self.opens = 0

    def __call__(self):
        self.opens += 1
        transport = self.connect()
        if self.opens == 1:
            return FaultyTransport(transport, disconnect_every=self.after)
        return transport


@pytest.mark.parametrize("kind", KINDS)
def test_the_same_session_over_every_transport(kind, tmp_path):
    handle = start_simulator(kind=kind, store=tmp_path)
    events: list = []
    connect = PulledOnce(handle.connect_factory(), after=40_000)
    session = MachineSession(connect, on_event=events.append, port=handle.url, timeout=3.0,
                             retry=RetryPolicy(attempts=4, first_delay=0.02))
    try:
        info = session.connect()
        assert info.model == "SWG091N2" and info.protocol == "1.1"
        data = tube_program(20, 300).encode()  # ~150 kB, 602 courses
        result = session.upload("job.k", data)
        # one resume; a reopen may need a second try while the OS releases the old port lock
        assert result.resumes == 1 and 2 <= connect.opens <= 3
        assert (tmp_path / "job.k").read_bytes() == data
        assert handle.machine.files.commit_log == [("job.k", result.sha256)]
        resumed = [e.offset for e in events if isinstance(e, UploadProgress) and e.resumed]
        assert len(resumed) == 1 and 0 < resumed[0] < len(data)
        session.start("job.k")
        job = session.wait_finished(timeout=30)
        assert job.courses == 602 and session.state is SessionState.FINISHED
        courses = [e.course for e in events if isinstance(e, KnitProgress)]
        assert courses == list(range(1, 603))
        assert sum(isinstance(e, JobFinished) for e in events) == 1
        assert session.stats()["reconnects"] == 1  # one loss, however many attempts it took
    finally:
        session.close()
        handle.stop()
    assert session.state is SessionState.DISCONNECTED
