"""The worker on a stick port (``folder://DIR``: a temporary folder as the stick): each planned
job is exported and left ``exported``; a pulled, missing, full or read-only stick pauses the
queue with the reason, leaves no half file and loses nothing; the operator marks a job knitted
or exports it again."""

from __future__ import annotations

import shutil

import pytest
from stick_fakes import listing, pulled_writer, quota_writer, read_only_writer
from test_worker_real import encode_sample_tube

from planner.errors import MachineError
from station.jobs import JobState
from station.stages import InlinePlanRunner
from station.stick.jobs import last_export, mark_knitted
from station.stick.manifest import MANIFEST, read_manifest
from station.stick.port import DrivePort
from station.worker import Worker, WorkerOptions

S = JobState


def run(q, port: DrivePort, plan=encode_sample_tube):
    worker = Worker(q, plan=plan, runner=InlinePlanRunner(), connect=lambda: port,
                    options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01,
                                          status_interval=0.0))
    return worker.run()


def test_each_planned_job_is_exported_and_waits_for_the_operator(q, mesh, tmp_path):
    stick = tmp_path / "stick"
    stick.mkdir()
    a, b = q.add(mesh, name="sock"), q.add(mesh, name="glove", copies=2)
    summary = run(q, DrivePort(f"folder://{stick}"))
    assert summary.exported == [a.id, b.id] and summary.done == [] and not summary.paused
    entries = {e.name: e for e in read_manifest(stick)}
    assert sorted(entries) == ["glove-2.dat", "sock-1.dat"]
    for job, name in ((a, "sock-1.dat"), (b, "glove-2.dat")):
        job = q.get(job.id)
        assert job.state is S.EXPORTED and f"exported as {name} to {stick}" in job.reason
        dat = (q.folder(job) / job.artefacts["dat"]).read_bytes()
        assert (stick / name).read_bytes() == dat and entries[name].job == job.id
        assert entries[name].courses == job.total_courses
        assert last_export(q.history(job.id)).reason == job.reason
    status = q.machine_status()[1]
    assert status["link"]["model"] == "USB stick" and status["link"]["counters"]["files"] == 2
    done = mark_knitted(q, b.id, "both copies fine")
    assert done.state is S.DONE and done.copies_done == 2 and "both copies fine" in done.reason
    with pytest.raises(Exception, match="not exported"):
        mark_knitted(q, b.id)
    # exported again on the operator's retry: same name, same job, no clash
    assert q.retry(a.id).state is S.PLANNED
    assert run(q, DrivePort(f"folder://{stick}")).exported == [a.id]
    assert listing(stick) == ["glove-2.dat", MANIFEST, "sock-1.dat"]


@pytest.mark.parametrize("writer, why", [
    (pulled_writer(3000), "nothing was left under that name"),
    (quota_writer(2000), "the stick is full"),
    (read_only_writer(), "the stick is read-only"),
])
def test_a_failing_stick_pauses_the_queue_and_loses_nothing(q, mesh, tmp_path, writer, why):
    stick = tmp_path / "stick"
    stick.mkdir()
    job = q.add(mesh, name="sock")
    summary = run(q, DrivePort(f"folder://{stick}", writer=writer))
    assert summary.exported == [] and why in summary.paused and "not exported" in summary.paused
    assert q.get(job.id).state is S.PLANNED  # planned, its program kept
    assert listing(stick) == []  # no half file, no temporary, no manifest
    q.resume()
    assert run(q, DrivePort(f"folder://{stick}")).exported == [job.id]
    assert listing(stick) == [MANIFEST, "sock-1.dat"]


def test_a_missing_or_vanished_stick_pauses_until_it_is_back(q, mesh, tmp_path):
    stick = tmp_path / "stick"
    job = q.add(mesh, name="sock")
    summary = run(q, DrivePort(f"folder://{stick}"))
    assert "does not exist; insert the stick" in summary.paused
    assert q.get(job.id).state is S.PLANNED and q.paused
    stick.mkdir()
    q.resume()
    assert run(q, DrivePort(f"folder://{stick}")).exported == [job.id]
    shutil.rmtree(stick)
    q.retry(job.id)
    summary = run(q, DrivePort(f"folder://{stick}"))
    assert "does not exist" in summary.paused and q.get(job.id).state is S.PLANNED


def test_a_program_that_fails_the_check_fails_its_job_and_the_queue_goes_on(q, mesh, tmp_path):
    stick = tmp_path / "stick"
    stick.mkdir()

    def plan(request, progress):
        outcome = encode_sample_tube(request, progress)
        if request.job_name == "broken":
            path = request.folder / "program.dat"
            path.write_bytes(path.read_bytes()[:-10])
        return outcome

    bad, good = q.add(mesh, name="broken"), q.add(mesh, name="sock")
    summary = run(q, DrivePort(f"folder://{stick}"), plan=plan)
    assert summary.failed == [bad.id] and summary.exported == [good.id] and not summary.paused
    assert "would not knit" in q.get(bad.id).reason
    assert listing(stick) == [MANIFEST, "sock-2.dat"]


def test_a_stick_port_cannot_be_asked_what_a_machine_knits(tmp_path):
    port = DrivePort(f"drive://{tmp_path}")
    assert port.is_idle() and port.require_mount
    for call in (lambda: port.machine_status(), lambda: port.upload("a.dat", b"", print),
                 lambda: port.start("a.dat", from_course=0)):
        with pytest.raises(MachineError, match="is a USB stick"):
            call()
    with pytest.raises(Exception, match="absolute folder"):
        DrivePort("drive://media/usb")


def test_a_drive_port_on_the_stations_own_disk_pauses_and_writes_nothing(q, mesh, tmp_path):
    from station.stick.mount import mount_point

    if mount_point(tmp_path) is not None:
        pytest.skip(f"{tmp_path} is on a mounted drive here")
    stick = tmp_path / "media-usb"
    stick.mkdir()  # the mount point exists, but no stick is mounted on it
    job = q.add(mesh, name="sock")
    summary = run(q, DrivePort(f"drive://{stick}"))
    assert "is not on a mounted drive" in summary.paused
    assert q.get(job.id).state is S.PLANNED and listing(stick) == []
