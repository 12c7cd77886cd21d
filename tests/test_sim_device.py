"""The simulator's device loop spoken to message by message (the protocol, not the session)."""

from __future__ import annotations

import hashlib

import pytest

from drivers.link import messages as m
from drivers.link.error_codes import ErrorCode
from drivers.link.reliable import ReliableLink
from simulators.device import DeviceLoop
from simulators.machine import SimulatedMachine
from simulators.samples import tube_program


@pytest.fixture
def talk():
    device = DeviceLoop(SimulatedMachine()).start()
    link = ReliableLink(device.connect_in_process(), accept_kinds=m.KINDS)
    link.wait_ready(2.0)

    def call(msg, *, reply=True):
        m.send_message(link, msg, timeout=2.0)
        if not reply:
            return None
        while True:
            got = m.receive_message(link, 2.0)
            assert got is not None, f"no reply to {msg}"
            if not isinstance(got, (m.StateEvent, m.ProgressEvent)):
                return got

    yield call, device
    link.close()
    device.stop()


def test_requests_before_hello_are_refused(talk):
    call, _ = talk
    got = call(m.StatusRequest())
    assert isinstance(got, m.Error) and got.code == ErrorCode.NOT_IDENTIFIED
    ident = call(m.Hello())
    assert isinstance(ident, m.Ident) and (ident.major, ident.needles) == (1, 540)
    assert isinstance(call(m.StatusRequest()), m.StatusReport)


def test_upload_needs_verify_before_commit_and_a_repeat_commit_is_done(talk):
    call, device = talk
    call(m.Hello())
    data = tube_program(3, 3).encode()
    digest = hashlib.sha256(data).digest()
    assert call(m.UploadBegin("t.k", len(data), digest)) == m.UploadReady("t.k", 0)
    gap = call(m.UploadChunk(100, data[100:]))
    assert isinstance(gap, m.Error) and gap.code == ErrorCode.OFFSET_GAP
    call(m.UploadChunk(0, data), reply=False)
    status = call(m.StatusRequest())
    assert status.state == m.DeviceState.UPLOADING and status.upload_offset == len(data)
    early = call(m.UploadCommit("t.k"))
    assert isinstance(early, m.Error) and early.code == ErrorCode.NOT_VERIFIED
    assert call(m.UploadVerify("t.k")) == m.VerifyReport("t.k", len(data), digest)
    assert call(m.UploadCommit("t.k")) == m.Ok(m.UploadCommit.KIND)
    assert call(m.UploadCommit("t.k")) == m.Ok(m.UploadCommit.KIND)  # reply lost, sent again
    assert device.machine.files.commit_log == [("t.k", digest.hex())]
    assert call(m.StatusRequest()).state == m.DeviceState.READY


def test_job_control_errors_carry_the_table_code(talk):
    call, _ = talk
    call(m.Hello())
    got = call(m.Start("none.k", 1))
    assert isinstance(got, m.Error) and got.code == ErrorCode.NO_FILE
    assert "upload and commit it first" in got.text
    got = call(m.Pause())
    assert isinstance(got, m.Error) and got.code == ErrorCode.WRONG_STATE
    assert call(m.Bye()) == m.ByeAck()
