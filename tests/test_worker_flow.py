"""Worker control flow with stand-in stages: order, copies, retries, faults, cancel, stop, lock,
start-up recovery. The stand-ins only record what they are asked to do; the real planner,
codec, session and simulator are exercised in tests/test_worker_real.py and the demo tests."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pytest

from drivers.session.records import MachineStatus
from planner.errors import InputError, MachineError
from station.jobs import JobState
from station.machine_link import KnitStopped, LinkSnapshot
from station.queue import JobQueue
from station.stages import InlinePlanRunner, PlanOutcome, ProcessPlanRunner
from station.worker import Worker, WorkerLockError, WorkerOptions

S = JobState
COURSES = 5


def recorded_plan(request, progress):
    """Stand-in plan stage: writes a .dat-named file and notes the call in plans.log."""
    only = os.environ.get("KS_TEST_PLAN_DELAY_ONLY")  # delay just this job's plan
    delay = float(os.environ.get("KS_TEST_PLAN_DELAY", "0")) if only in (None,
                                                                        request.job_name) else 0
    progress("plan", 0.0, "start")
    time.sleep(delay)
    if "bad" in request.job_name:
        raise InputError(f"{request.mesh}: stand-in refuses this mesh")
    (request.folder / "program.dat").write_bytes(request.mesh.read_bytes())
    with open(request.folder.parent.parent / "plans.log", "a") as f:
        f.write(f"{request.job_name}\n")
    progress("plan", 1.0, "done")
    return PlanOutcome(artefacts={"dat": "program.dat"}, total_courses=COURSES,
                       stats={"stitches": 10})


class ScriptedLink:
    """Stand-in machine link: counts uploads, 'knits' by calling on_course, fails on cue."""

    def __init__(self, log: Path, *, upload_failures: int = 0, fault_at: int | None = None,
                 course_delay: float = 0.0, upload_delay: float = 0.0):
        self.log = log
        self.upload_failures = upload_failures
        self.fault_at = fault_at
        self.course_delay = course_delay
        self.upload_delay = upload_delay
        self.uploads: list[str] = []
        self.starts: list[tuple[str, int]] = []
        self.state = "idle"

    def _note(self, text: str) -> None:
        with open(self.log, "a") as f:
            f.write(text + "\n")

    def snapshot(self):
        return LinkSnapshot(state=self.state, port="scripted", simulated=True,
                            counters={"uploads": len(self.uploads)})

    def is_idle(self):
        return self.state == "idle"

    def upload(self, name, data, on_progress):
        time.sleep(self.upload_delay)
        if self.upload_failures > 0:
            self.upload_failures -= 1
            raise MachineError(f"{name}: no ack (scripted failure)")
        on_progress(len(data), len(data))
        self.uploads.append(name)

    def machine_status(self):
        # a fresh stand-in machine holds nothing (what a restarted worker asks first)
        return MachineStatus(state=self.state, file="", course=0, courses=0, pass_=0,
                             carriers=(), upload_offset=0)

    def start(self, name, *, from_course):
        self.starts.append((name, from_course))
        self.state = "knitting"

    def follow(self, name, *, from_course, on_course, should_stop):
        try:
            for course in range(from_course + 1, COURSES + 1):
                if should_stop():
                    raise KnitStopped("stopped", course=course - 1)
                time.sleep(self.course_delay)
                if course == self.fault_at:
                    self.fault_at = None
                    err = MachineError(f"yarn break at course {course}")
                    err.course = course
                    raise err
                on_course(course, COURSES)
            self._note(f"knitted {name}")
            return COURSES
        finally:
            self.state = "idle"

    def close(self):
        pass


def make_worker(q, link, **opts):
    opts.setdefault("exit_when_empty", True)
    opts.setdefault("poll_seconds", 0.01)
    return Worker(q, plan=recorded_plan, connect=lambda: link, runner=InlinePlanRunner(),
                  options=WorkerOptions(**opts))


def test_jobs_run_in_order_with_copies_and_full_history(q, mesh, tmp_path):
    link = ScriptedLink(tmp_path / "knits.log")
    a = q.add(mesh, name="a", copies=2)
    b = q.add(mesh, name="b")
    q.set_priority(b.id, 1)
    summary = make_worker(q, link).run()
    assert summary.done == [b.id, a.id] and summary.failed == []
    assert link.uploads == [f"job{b.id:05d}.dat", f"job{a.id:05d}.dat", f"job{a.id:05d}.dat"]
    ja = q.get(a.id)
    assert ja.state is S.DONE and ja.copies_done == 2 and ja.last_course == COURSES
    assert [h.new.value for h in q.history(a.id)] == [
        "queued", "planning", "planned", "transferring", "ready", "knitting", "planned",
        "transferring", "ready", "knitting", "done"]
    assert (tmp_path / "data" / "plans.log").read_text().split() == ["b", "a"]  # planned once
    _, status = q.machine_status()
    assert status["stage"] == "stopped" and status["link"]["simulated"] is True


def test_plan_failure_fails_that_job_and_the_queue_goes_on(q, mesh, tmp_path):
    bad = q.add(mesh, name="bad-one")
    good = q.add(mesh, name="good")
    summary = make_worker(q, ScriptedLink(tmp_path / "k.log")).run()
    assert summary.failed == [bad.id] and summary.done == [good.id]
    assert "stand-in refuses this mesh" in q.get(bad.id).reason
    assert not q.paused


def test_transfer_is_retried_then_succeeds(q, mesh, tmp_path):
    job = q.add(mesh)
    link = ScriptedLink(tmp_path / "k.log", upload_failures=2)
    assert make_worker(q, link, transfer_retries=3).run().done == [job.id]
    warnings = [e.message for e in q.logs() if e.level == "warning"]
    assert sum("transfer attempt" in w for w in warnings) == 2


def test_transfer_giving_up_fails_the_job_and_pauses(q, mesh, tmp_path):
    job = q.add(mesh)
    other = q.add(mesh, name="other")
    link = ScriptedLink(tmp_path / "k.log", upload_failures=5)
    summary = make_worker(q, link, transfer_retries=2).run()
    assert summary.failed == [job.id]
    assert q.get(job.id).state is S.FAILED and "after 2 attempt(s)" in q.get(job.id).reason
    assert q.paused and q.get(other.id).state is S.QUEUED  # not touched while paused
    assert link.uploads == []


def test_machine_fault_records_course_pauses_and_resumes_from_that_course(q, mesh, tmp_path):
    job = q.add(mesh)
    link = ScriptedLink(tmp_path / "k.log", fault_at=3)
    summary = make_worker(q, link).run()
    failed = q.get(job.id)
    assert summary.failed == [job.id] and failed.state is S.FAILED
    assert failed.reason.startswith("machine fault at course 3") and failed.last_course == 3
    assert q.paused and "course 3" in q.pause_reason
    q.retry(job.id, from_course=2)
    q.resume()
    assert make_worker(q, link).run().done == [job.id]
    assert link.starts == [(f"job{job.id:05d}.dat", 0), (f"job{job.id:05d}.dat", 2)]


def test_cancel_from_another_connection_stops_knitting(q, mesh, tmp_path):
    job = q.add(mesh)
    link = ScriptedLink(tmp_path / "k.log", course_delay=0.05)
    worker = make_worker(q, link, status_interval=0.0)
    t = threading.Thread(target=worker.run)
    t.start()
    with JobQueue(q.data_root) as other:
        deadline = time.monotonic() + 10
        while other.get(job.id).state is not S.KNITTING and time.monotonic() < deadline:
            time.sleep(0.01)
        other.cancel(job.id)
    t.join(10)
    assert not t.is_alive()
    assert q.get(job.id).state is S.CANCELLED
    assert not (tmp_path / "k.log").exists()  # never reported knitted


def test_stop_during_knitting_interrupts_at_the_course(q, mesh, tmp_path):
    job = q.add(mesh)
    link = ScriptedLink(tmp_path / "k.log", course_delay=0.1)
    worker = make_worker(q, link, status_interval=0.0)
    t = threading.Thread(target=worker.run)
    t.start()
    while q.get(job.id).last_course < 2:
        time.sleep(0.01)
    worker.request_stop("test stop")
    t.join(10)
    j = q.get(job.id)
    assert j.state is S.INTERRUPTED and "test stop" in j.reason and j.last_course >= 2


def test_stop_during_planning_in_a_process_gives_the_job_back(q, mesh, tmp_path, monkeypatch):
    monkeypatch.setenv("KS_TEST_PLAN_DELAY", "30")
    job = q.add(mesh)
    worker = Worker(q, plan=recorded_plan, connect=lambda: ScriptedLink(tmp_path / "k"),
                    runner=ProcessPlanRunner(start_method="fork"),
                    options=WorkerOptions(poll_seconds=0.01))
    t = threading.Thread(target=worker.run)
    t.start()
    while q.get(job.id).state is not S.PLANNING:
        time.sleep(0.01)
    t0 = time.monotonic()
    worker.request_stop("SIGTERM")
    t.join(10)
    assert time.monotonic() - t0 < 5  # the 30 s planning process was killed, not awaited
    assert q.get(job.id).state is S.QUEUED
    assert "stopped during planning" in q.get(job.id).reason


def test_plan_errors_cross_the_process_boundary_with_their_message(q, mesh, tmp_path):
    job = q.add(mesh, name="bad")
    worker = Worker(q, plan=recorded_plan, connect=lambda: ScriptedLink(tmp_path / "k"),
                    runner=ProcessPlanRunner(start_method="fork"),
                    options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01))
    worker.run()
    assert q.get(job.id).state is S.FAILED and "stand-in refuses" in q.get(job.id).reason


def test_second_worker_on_the_same_root_is_refused(q, tmp_path):
    link = ScriptedLink(tmp_path / "k")
    first = make_worker(q, link, exit_when_empty=False)
    t = threading.Thread(target=first.run)
    t.start()
    try:
        deadline = time.monotonic() + 5
        while q.machine_status() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        with JobQueue(q.data_root) as other, pytest.raises(WorkerLockError, match="pid"):
            make_worker(other, link).run()
    finally:
        first.request_stop()
        t.join(5)


def test_start_up_recovery_pauses_unless_unattended(q, mesh, tmp_path):
    crashed = q.add(mesh, name="crashed")
    waiting = q.add(mesh, name="waiting")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        q.transition(crashed.id, s, "as a dead worker left it")
    summary = make_worker(q, ScriptedLink(tmp_path / "k")).run()
    assert summary.recovered == [crashed.id] and summary.done == []
    assert q.get(crashed.id).state is S.INTERRUPTED and q.paused
    assert q.get(waiting.id).state is S.QUEUED
    summary = make_worker(q, ScriptedLink(tmp_path / "k"), unattended=True).run()
    assert summary.done == [waiting.id]
    assert q.get(crashed.id).state is S.INTERRUPTED  # never resumed without the operator


def test_next_job_is_planned_while_the_current_one_knits_and_only_once(q, mesh, tmp_path):
    link = ScriptedLink(tmp_path / "knits.log", course_delay=0.05)
    a, b, c = q.add(mesh, name="a"), q.add(mesh, name="b"), q.add(mesh, name="c")
    summary = make_worker(q, link).run()
    assert summary.done == [a.id, b.id, c.id] and summary.failed == []

    def at(job_id, state):
        return next(h.at for h in q.history(job_id) if h.new is state)

    # b was planned while a knitted, c while b knitted: planning overlapped knitting
    assert at(a.id, S.KNITTING) <= at(b.id, S.PLANNING) <= at(b.id, S.PLANNED) <= at(a.id,
                                                                                    S.DONE)
    assert at(b.id, S.KNITTING) <= at(c.id, S.PLANNED) <= at(b.id, S.DONE)
    assert (tmp_path / "data" / "plans.log").read_text().split() == ["a", "b", "c"]
    assert link.uploads == [f"job{j.id:05d}.dat" for j in (a, b, c)]  # queue order kept
    for job in (b, c):
        assert [h.new.value for h in q.history(job.id)] == [
            "queued", "planning", "planned", "transferring", "ready", "knitting", "done"]


def test_without_plan_ahead_planning_waits_for_the_knitting(q, mesh, tmp_path):
    link = ScriptedLink(tmp_path / "knits.log")
    a, b = q.add(mesh, name="a"), q.add(mesh, name="b")
    make_worker(q, link, plan_ahead=False).run()
    b_planning = next(h.at for h in q.history(b.id) if h.new is S.PLANNING)
    assert b_planning >= next(h.at for h in q.history(a.id) if h.new is S.DONE)


def test_a_failing_plan_ahead_fails_that_job_and_the_current_one_still_knits(q, mesh,
                                                                              tmp_path):
    link = ScriptedLink(tmp_path / "knits.log", course_delay=0.02)
    a, bad = q.add(mesh, name="a"), q.add(mesh, name="bad-ahead")
    summary = make_worker(q, link).run()
    assert summary.done == [a.id] and summary.failed == [bad.id]
    assert q.get(bad.id).state is S.FAILED and "stand-in refuses" in q.get(bad.id).reason
    assert next(h.at for h in q.history(bad.id) if h.new is S.FAILED) <= next(
        h.at for h in q.history(a.id) if h.new is S.DONE)


def test_a_job_cancelled_before_its_plan_ahead_is_not_planned(q, mesh, tmp_path):
    a, b = q.add(mesh, name="a"), q.add(mesh, name="b")

    class CancelOnUpload(ScriptedLink):
        def upload(self, name, data, on_progress):
            q.cancel(b.id)  # the operator cancels b while a goes to the machine
            return super().upload(name, data, on_progress)

    link = CancelOnUpload(tmp_path / "knits.log")
    summary = make_worker(q, link).run()
    assert summary.done == [a.id] and q.get(b.id).state is S.CANCELLED
    assert (tmp_path / "data" / "plans.log").read_text().split() == ["a"]


def test_a_job_queued_with_no_verify_says_so_in_its_history(q, mesh, tmp_path):
    from planner.pipeline import PlanParams
    from station.cli import main

    checked = q.add(mesh, name="checked")
    assert main(["queue", "--config", str(write_config(tmp_path, q)), "add", str(mesh),
                 "--name", "unchecked", "--no-verify"]) == 0
    unchecked = q.jobs()[-1]
    assert unchecked.params == PlanParams(start=(0,), end=(1,), verify=False)
    make_worker(q, ScriptedLink(tmp_path / "k")).run()
    planned = {j.id: [h.reason for h in q.history(j.id) if h.new is S.PLANNED][0]
               for j in (checked, unchecked)}
    assert planned[checked.id] == "planned: 5 courses"  # the stand-in proves nothing
    assert "NOT verified (--no-verify)" in planned[unchecked.id]


def write_config(tmp_path: Path, q: JobQueue) -> Path:
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'data_root = "{q.data_root}"\n')
    return cfg
