"""Machine pause / resume / abort asked for through the queue (what the UI's machine screen
does; the UI and the worker may be separate processes), carried out by the worker on the real
session and the bundled simulator: paused means the course stops moving and the published
status says so; abort interrupts the job at its course and pauses the queue."""

from __future__ import annotations

import threading
import time

from drivers.shima import encode_dat
from planner.knitout import parse_knitout
from planner.profile import MachineProfile
from simulators.passes import course_count, split_passes
from simulators.samples import tube_program
from station.config import StationConfig
from station.jobs import JobState
from station.session_link import open_machine
from station.stages import InlinePlanRunner, PlanOutcome
from station.worker import Worker, WorkerOptions

S = JobState


def long_tube(request, progress):
    """A 40-course sample tube: long enough at 60 passes/s to pause in the middle."""
    program = parse_knitout(tube_program(width=6, courses=40))
    (request.folder / "program.dat").write_bytes(encode_dat(program, MachineProfile()))
    return PlanOutcome(artefacts={"dat": "program.dat"},
                       total_courses=course_count(split_passes(program)))


def wait(condition, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not reached in time"
        time.sleep(0.02)


def status(q) -> dict:
    published = q.machine_status()
    return published[1] if published else {}


def test_pause_freezes_the_course_resume_finishes_abort_interrupts(q, mesh):
    cfg = StationConfig(data_root=q.data_root, sim_speed=60)
    worker = Worker(q, plan=long_tube, runner=InlinePlanRunner(),
                    connect=lambda: open_machine(cfg),
                    options=WorkerOptions(poll_seconds=0.02, status_interval=0.02,
                                          plan_ahead=False))
    first, second = q.add(mesh, name="first"), q.add(mesh, name="second")
    thread = threading.Thread(target=worker.run)
    thread.start()
    try:
        wait(lambda: status(q).get("course", 0) >= 2 and q.get(first.id).state is S.KNITTING)
        q.request_machine("pause", "test")
        wait(lambda: status(q).get("link", {}).get("state") == "paused")
        course = status(q)["course"]
        time.sleep(0.4)  # 24 passes' time: the machine would have moved on
        assert status(q)["course"] == course and status(q)["link"]["state"] == "paused"
        assert q.get(first.id).state is S.KNITTING
        q.request_machine("resume", "test")
        wait(lambda: q.get(first.id).state is S.DONE)
        wait(lambda: status(q).get("course", 0) >= 2 and q.get(second.id).state is S.KNITTING)
        q.request_machine("abort", "operator saw a dropped stitch")
        wait(lambda: q.get(second.id).state is S.INTERRUPTED and q.paused)  # two commits
        j = q.get(second.id)
        assert f"aborted at course {j.last_course}: operator saw a dropped stitch" in j.reason
        assert 0 < j.last_course < j.total_courses
        assert f"from course {j.last_course}" in q.pause_reason
    finally:
        worker.request_stop("test over")
        thread.join(20)
    messages = [e.message for e in q.logs(after=0)]
    assert f"job {first.id}: machine paused (test)" in messages
    assert f"job {first.id}: machine resumed (test)" in messages


def test_a_yarn_break_names_its_course_once_in_the_reason(q, mesh):
    """The session's message opens with the course the reason already starts with."""
    from simulators.faults import FaultPlan

    cfg = StationConfig(data_root=q.data_root, sim_speed=0)
    job = q.add(mesh)
    Worker(q, plan=long_tube, runner=InlinePlanRunner(),
           connect=lambda: open_machine(cfg, sim_faults=FaultPlan(yarn_break_at=4)),
           options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01)).run()
    reason = q.get(job.id).reason
    assert reason.startswith("machine fault at course 4: yarn break")
    assert "the machine stopped at course" not in reason
    assert q.pause_reason.count("course 4") <= 2  # the reason's, and the simulator's own
