"""The session against the simulator over in-memory transports: jobs, faults, recovery."""

from __future__ import annotations

import hashlib
import time

import pytest

from drivers.link.error_codes import ErrorCode
from drivers.link.errors import ProtocolVersionError
from drivers.session import (
    FileRejectedError,
    JobFaultError,
    JobFinished,
    KnitProgress,
    LinkLost,
    MachineFault,
    MachineGoneError,
    MachineSession,
    RetryPolicy,
    SessionState,
    SessionStateError,
    StateChanged,
    UploadCommitted,
    UploadProgress,
)
from simulators.device import DeviceLoop
from simulators.faults import FaultPlan
from simulators.machine import SimulatedMachine
from simulators.samples import tube_program

S = SessionState
FAST = RetryPolicy(attempts=4, first_delay=0.01, max_delay=0.05)


class Sim:
    """A simulator in this process plus a session on it, closed at the end of the test."""

    def __init__(self, tmp_path=None, faults: FaultPlan | None = None, speed=None,
                 version=(1, 1), timeout=2.0, retry=FAST):
        self.machine = SimulatedMachine(store=tmp_path, speed=speed)
        self.device = DeviceLoop(self.machine, faults, version=version).start()
        self.events: list = []
        self.opens = 0
        self.session = MachineSession(self._connect, on_event=self.events.append,
                                      retry=retry, timeout=timeout, port="test")

    def _connect(self):
        self.opens += 1
        return self.device.connect_in_process()

    def of(self, cls) -> list:
        return [e for e in self.events if isinstance(e, cls)]

    def close(self) -> None:
        self.session.close()
        self.device.stop()


@pytest.fixture
def sim(tmp_path):
    made: list[Sim] = []

    def make(**kw) -> Sim:
        s = Sim(tmp_path, **kw)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


def test_a_whole_job_walks_the_states_and_reports_every_course(sim, tmp_path):
    s = sim()
    info = s.session.connect()
    assert (info.model, info.needles, info.protocol) == ("SWG091N2", 540, "1.1")
    data = tube_program(4, 5).encode()
    result = s.session.upload("tube.k", data)
    assert result.size == len(data) and result.sha256 == hashlib.sha256(data).hexdigest()
    assert (tmp_path / "tube.k").read_bytes() == data
    s.session.start("tube.k")
    job = s.session.wait_finished(timeout=10)
    assert job.courses == 12 and s.session.state is S.FINISHED
    path = [e.new for e in s.of(StateChanged)]
    assert path == [S.CONNECTING, S.IDENTIFIED, S.IDLE, S.UPLOADING, S.READY, S.KNITTING,
                    S.FINISHED]
    assert [e.course for e in s.of(KnitProgress)] == list(range(1, 13))
    assert s.of(KnitProgress)[-1].carriers == ("3",)
    assert s.of(UploadProgress)[-1].offset == len(data)
    assert len(s.of(UploadCommitted)) == 1 and len(s.of(JobFinished)) == 1
    health = s.session.stats()
    assert health["bytes_out"] > len(data) and health["frames_in"] > 0
    assert health["rtt_ms"] > 0 and health["reconnects"] == 0


def test_closing_round_trip_delivers_the_last_event(sim):
    s = sim()
    s.session.connect()
    s.session.upload("t.k", tube_program(3, 4).encode())
    s.session.start()
    deadline = time.monotonic() + 5
    while s.machine.state != "finished" and time.monotonic() < deadline:
        time.sleep(0.01)  # the machine finishes while the host does not listen
    assert s.machine.state == "finished"
    s.session.close()  # BYE: every event queued before it arrives before BYE_ACK
    assert [e.course for e in s.of(KnitProgress)] == list(range(1, 11))
    assert len(s.of(JobFinished)) == 1
    assert s.session.state is S.DISCONNECTED


def test_version_mismatch_is_one_error_and_no_hang(sim):
    s = sim(version=(2, 0))
    t0 = time.monotonic()
    with pytest.raises(ProtocolVersionError) as info:
        s.session.connect()
    assert time.monotonic() - t0 < 2.0
    assert "2.0" in str(info.value) and "1.1" in str(info.value)
    assert s.opens == 1 and s.of(LinkLost) == []  # no retry loop
    assert s.session.state is S.DISCONNECTED


def test_yarn_break_mid_job_is_a_fault_event_with_the_course(sim):
    s = sim(faults=FaultPlan(yarn_break_at=6))
    s.session.connect()
    s.session.upload("t.k", tube_program(3, 6).encode())
    s.session.start()
    with pytest.raises(JobFaultError) as info:
        s.session.wait_finished(timeout=10)
    assert info.value.course == 6 and info.value.code == ErrorCode.YARN_BREAK
    assert "yarn break on carrier 3 at course 6" in str(info.value)
    fault = s.of(MachineFault)
    assert len(fault) == 1 and fault[0].course == 6
    assert [e.course for e in s.of(KnitProgress)] == [1, 2, 3, 4, 5]
    assert s.session.state is S.FAULT
    assert s.session.status().fault_course == 6
    s.session.start(from_course=6)  # the operator mended the yarn
    assert s.session.wait_finished(timeout=10).courses == 14


def test_pulled_cable_mid_upload_resumes_from_the_acknowledged_offset(sim, tmp_path):
    s = sim(faults=FaultPlan(disconnect_every=300_000, disconnects=1))
    s.session.connect()
    data = tube_program(40, 400).encode()  # about 480 kB
    result = s.session.upload("big.k", data)
    assert result.resumes == 1 and s.session.reconnects == 1
    progress = s.of(UploadProgress)
    resumed = [e for e in progress if e.resumed]
    assert len(resumed) == 1
    before = [e.offset for e in progress[:progress.index(resumed[0])]]
    assert 0 < max(before) <= resumed[0].offset < len(data)  # never behind what was acked
    assert (tmp_path / "big.k").read_bytes() == data
    assert s.machine.files.commit_log == [("big.k", result.sha256)]
    lost = s.of(LinkLost)
    assert len(lost) == 1 and "closed" in lost[0].reason
    states = [e.new for e in s.of(StateChanged)]
    assert states[3:] == [S.UPLOADING, S.DISCONNECTED, S.CONNECTING, S.IDENTIFIED, S.UPLOADING,
                          S.READY]


def test_reboot_mid_upload_restarts_the_link_and_resumes(sim, tmp_path):
    s = sim(faults=FaultPlan(reboot_at=200_000))
    s.session.connect()
    data = tube_program(40, 400).encode()
    result = s.session.upload("big.k", data)
    assert s.device.reboots == 1 and result.resumes >= 1
    assert s.session.stats()["resets"] >= 1  # the device's link started over
    resumed = [e for e in s.of(UploadProgress) if e.resumed]
    assert resumed and resumed[0].offset > 0
    assert (tmp_path / "big.k").read_bytes() == data
    assert len(s.machine.files.commit_log) == 1


def test_a_stalled_machine_is_waited_for(sim, tmp_path):
    s = sim(faults=FaultPlan(stall_at=100_000, stall_seconds=0.4))
    s.session.connect()
    data = tube_program(30, 300).encode()
    s.session.upload("s.k", data)
    assert (tmp_path / "s.k").read_bytes() == data
    assert s.session.stats()["retransmits"] > 0


def test_machine_gone_mid_job_is_a_clear_error(sim):
    s = sim(speed=50.0, timeout=0.5)
    s.session.connect()
    s.session.upload("t.k", tube_program(3, 40).encode())
    s.session.start()
    s.device.stop()  # the machine is switched off
    t0 = time.monotonic()
    with pytest.raises(MachineGoneError) as info:
        s.session.wait_finished(timeout=30)
    assert time.monotonic() - t0 < 10
    assert "test" in str(info.value) and "connection attempts failed" in str(info.value)
    assert len(s.of(LinkLost)) == FAST.attempts  # one event per reconnect attempt


def test_pause_resume_abort(sim):
    s = sim(speed=100.0)
    s.session.connect()
    s.session.upload("t.k", tube_program(3, 60).encode())
    s.session.start()
    s.session.pause()
    assert s.session.state is S.PAUSED
    paused_at = s.session.status().course
    time.sleep(0.1)
    assert s.session.status().course == paused_at
    s.session.resume()
    assert s.session.state is S.KNITTING
    s.session.abort()
    assert s.session.state is S.READY and s.machine.job is None
    with pytest.raises(SessionStateError, match="cannot pause while the machine is ready"):
        s.session.pause()


def test_a_file_that_is_no_program_is_refused_at_commit(sim):
    s = sim()
    s.session.connect()
    with pytest.raises(FileRejectedError) as info:
        s.session.upload("junk.dat", b"\x00" * 5000)
    assert info.value.exit_code == 3 and info.value.code == ErrorCode.BAD_HEADER
    assert "magic" in str(info.value)
    assert s.session.state is S.IDLE and s.machine.files.files == {}


def test_start_needs_a_file(sim):
    s = sim()
    s.session.connect()
    with pytest.raises(SessionStateError, match="upload one first"):
        s.session.start()
    with pytest.raises(SessionStateError, match="call connect"):
        MachineSession(lambda: None).status()


def test_a_new_session_resumes_an_upload_an_earlier_one_lost(sim, tmp_path):
    from drivers.link.transport import FaultyTransport

    s = sim()
    data = tube_program(40, 400).encode()
    first = MachineSession(lambda: FaultyTransport(s.device.connect_in_process(),
                                                   disconnect_every=150_000),
                           retry=RetryPolicy(attempts=0), timeout=2.0)
    first.connect()
    with pytest.raises(MachineGoneError):
        first.upload("big.k", data)  # every connection dies: the sender gives up
    first.close()
    held = len(s.machine.files.partials["big.k"].data)
    assert 0 < held < len(data)
    s.session.connect()
    result = s.session.upload("big.k", data)  # e.g. `knit-station send` run again
    # it started where the machine was (the device may still have been storing chunks
    # that had arrived when `held` was read)
    assert held <= s.of(UploadProgress)[0].offset < len(data)
    assert (tmp_path / "big.k").read_bytes() == data and result.resumes == 0


def test_a_machine_that_restarts_mid_job_reports_the_lost_course(sim):
    data = tube_program(3, 80).encode()
    s = sim(speed=100.0, faults=FaultPlan(reboot_at=len(data) + 1500))
    s.session.connect()
    s.session.upload("t.k", data)
    s.session.start()
    with pytest.raises(JobFaultError) as info:
        s.session.wait_finished(timeout=20)
    assert info.value.code == ErrorCode.REBOOTED and s.device.reboots == 1
    done = [e.course for e in s.of(KnitProgress)]
    assert 0 < len(done) < 162 and info.value.course == done[-1] + 1
    assert f"restarted during course {done[-1] + 1}" in str(info.value)
    assert s.session.state is S.IDLE


def test_status_from_another_thread_while_a_job_is_followed(sim):
    import threading

    # 82 courses at 60 passes/s: over a second of knitting, so a loaded machine still gets
    # several status answers in (at 200 passes/s it once got only 2)
    s = sim(speed=60.0)
    s.session.connect()
    s.session.upload("t.k", tube_program(3, 40).encode())
    s.session.start()
    seen = []
    waiter = threading.Thread(target=lambda: seen.append(s.session.wait_finished(timeout=20)))
    waiter.start()
    courses = []
    while waiter.is_alive():
        courses.append(s.session.status().course)  # must not wait for the job to end
        time.sleep(0.02)
    waiter.join()
    assert seen and seen[0].courses == 82
    assert len(courses) > 3 and courses == sorted(courses)
