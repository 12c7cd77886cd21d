"""Machine pause, resume and abort from the machine screen, on the app's worker, the real
session and the bundled simulator: the keys appear only when the machine state allows them,
paused shows as PAUSED with the course and ETA standing still, m resumes, x asks before it
aborts (the job is interrupted at its course and the queue pauses); a fault shows as such."""

from __future__ import annotations

import time

import pytest
from test_worker_machine_control import long_tube
from tui_helpers import text_of, to_knitting, wait_for

from station.config import StationConfig
from station.jobs import JobState
from station.session_link import open_machine
from station.stages import InlinePlanRunner
from station.tui.app import KnitStationApp
from station.tui.screens.dialogs import ConfirmDialog
from station.tui.snapshot import Snapshot
from station.tui.widgets.job_progress import JobProgress
from station.tui.widgets.machine_panel import MachinePanel
from station.worker import Worker, WorkerOptions

S = JobState
SIZE = (80, 24)


def make_app(tmp_path) -> KnitStationApp:
    cfg = StationConfig(data_root=tmp_path / "data", sim_speed=25)

    def factory(queue):
        return Worker(queue, plan=long_tube, runner=InlinePlanRunner(),
                      connect=lambda: open_machine(cfg),
                      options=WorkerOptions(poll_seconds=0.02, status_interval=0.05,
                                            plan_ahead=False))

    return KnitStationApp(cfg, worker_factory=factory, poll_interval=0.05)


def detail(app) -> str:
    return text_of(app.screen.query_one("#job-detail"))


# once in three CI runs this saw the course shown PAUSED move on (10, then 15): the worker
# published "paused" before the course reports that came with the machine's answer;
# SessionLink.pause now hands those over first (tests/test_session_link_pause.py)
@pytest.mark.integration
async def test_pause_resume_and_abort_from_the_machine_screen(tmp_path, mesh):
    app = make_app(tmp_path)
    first = app.queue.add(mesh, name="first")
    second = app.queue.add(mesh, name="second")
    async with app.run_test(size=SIZE) as pilot:
        screen = app.screen
        assert not screen.enabled("pause_machine", ()) and not screen.enabled("abort_job", ())
        app.action_start_worker()
        await wait_for(pilot, lambda: app.snapshot.status.get("course", 0) >= 2 and
                       detail(app).startswith("course "), what="knitting shown")
        assert screen.enabled("pause_machine", ()) and not screen.enabled("resume_machine", ())
        await pilot.press("m")
        await wait_for(pilot, lambda: "PAUSED at course" in detail(app), what="paused shown")
        frozen = detail(app)
        assert "when resumed" in frozen and "ETA" in frozen
        assert "PAUSED on the machine" in text_of(screen.query_one("#job-title"))
        assert "link     PAUSED" in text_of(screen.query_one(MachinePanel))
        assert screen.enabled("resume_machine", ()) and not screen.enabled("pause_machine", ())
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.5:  # 12 passes' time at 25 passes/s
            await pilot.pause(0.05)
        assert detail(app) == frozen and app.queue.get(first.id).state is S.KNITTING
        await pilot.press("m")  # the same key resumes
        await wait_for(pilot, lambda: app.queue.get(first.id).state is S.DONE, what="done")
        await wait_for(pilot, lambda: app.queue.get(second.id).state is S.KNITTING and
                       screen.enabled("abort_job", ()), what="second knitting")
        await pilot.press("m")  # paused first, so the job cannot end before the abort lands
        await wait_for(pilot, lambda: "PAUSED at course" in detail(app), what="paused again")
        assert screen.enabled("abort_job", ())
        await pilot.press("x")
        assert isinstance(app.screen, ConfirmDialog)
        assert "Abort job 2 second" in text_of(app.screen.query_one("#question"))
        await pilot.press("y")
        await wait_for(pilot, lambda: app.queue.get(second.id).state is S.DONE or (
            app.queue.get(second.id).state is S.INTERRUPTED and app.queue.paused),
                       what="aborted")
        job = app.queue.get(second.id)
        assert job.state is S.INTERRUPTED, [e.message for e in app.queue.logs(after=0)][-8:]
        assert "aborted at course" in job.reason and app.queue.paused
        await wait_for(pilot, lambda: not screen.enabled("abort_job", ()), what="keys off")


async def test_a_fault_is_shown_as_a_fault(tmp_path, mesh):
    app = make_app(tmp_path)
    job = app.queue.add(mesh, name="tube")
    to_knitting(app.queue, job.id)
    app.queue.transition(job.id, S.FAILED, "machine fault at course 7: yarn break")
    async with app.run_test(size=SIZE):
        snap = Snapshot(jobs=tuple(app.queue.jobs()), worker_pid=1,
                        status={"stage": "fault", "job": {"id": job.id}, "course": 7,
                                "link": {"state": "fault"}})
        app.screen.query_one(JobProgress).show(snap)
        app.screen.query_one(MachinePanel).show(snap, "sim")
        assert text_of(app.screen.query_one("#job-detail")) == \
            "FAULT - machine fault at course 7: yarn break"
        assert "link     FAULT" in text_of(app.screen.query_one(MachinePanel))
