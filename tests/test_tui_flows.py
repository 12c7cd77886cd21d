"""Operator UI flows with Textual's Pilot: add a job from the file picker, run it on the
bundled simulator through the real session and watch it finish, cancel (asks first), a machine
fault that shows and pauses the queue, retry from a course, actions enabled by state, planner
screen mesh facts, log screen."""

from __future__ import annotations

import pytest
from test_worker_real import encode_sample_tube
from textual.widgets import (
    Button,
    Checkbox,
    DataTable,
    Input,
    Label,
    Select,
    SelectionList,
    Static,
)
from tui_helpers import click, dialog_read, text_of, two_loop_mesh, wait_for

from planner.pipeline import PlanParams
from simulators.faults import FaultPlan
from station.config import StationConfig
from station.data import DEMO_MESH
from station.jobs import JobState
from station.queue import JobQueue
from station.session_link import open_machine
from station.stages import InlinePlanRunner
from station.tui.app import KnitStationApp
from station.tui.screens.dialogs import AddJobDialog, ConfirmDialog, FilePickerDialog, RetryDialog
from station.tui.snapshot import Snapshot
from station.tui.widgets.job_progress import JobProgress
from station.tui.widgets.machine_panel import MachinePanel, SimulationBanner
from station.worker import Worker, WorkerOptions

S = JobState
SIZE = (110, 34)


def make_app(tmp_path, faults: FaultPlan | None = None, sim_speed: float = 0.0):
    cfg = StationConfig(data_root=tmp_path / "data", sim_speed=sim_speed)

    def factory(queue: JobQueue) -> Worker:
        return Worker(queue, plan=encode_sample_tube, runner=InlinePlanRunner(),
                      connect=lambda: open_machine(cfg, sim_faults=faults),
                      options=WorkerOptions(poll_seconds=0.02, status_interval=0.02))

    return KnitStationApp(cfg, worker_factory=factory, poll_interval=0.1,
                          browse_root=tmp_path)


@pytest.fixture
def sleeve(tmp_path):
    """A two-loop mesh (the job dialog checks loop ids against the mesh)."""
    return two_loop_mesh(tmp_path)


async def test_add_a_job_with_the_file_picker(tmp_path, sleeve):
    mesh = sleeve
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "a")
        assert isinstance(app.screen, FilePickerDialog)
        app.screen.query_one("#path", Input).value = str(tmp_path / "missing.obj")
        await pilot.click("#choose")
        assert "no such file" in text_of(app.screen.query_one("#error", Label))
        field = app.screen.query_one("#path", Input)
        field.value = str(mesh)
        field.focus()
        await pilot.press("enter")
        await pilot.pause()
        assert isinstance(app.screen, AddJobDialog)
        await dialog_read(pilot)
        app.screen.query_one("#copies", Input).value = "2"
        await click(pilot, "#add")
        [job] = app.queue.jobs()
        assert job.name == "tube" and job.copies == 2 and job.params.end == (1,)
        assert app.screen.query_one(DataTable).row_count == 1


async def test_bad_job_name_is_refused_in_the_dialog_and_nothing_is_queued(tmp_path, sleeve):
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2")
        app.push_screen(AddJobDialog(sleeve))
        await dialog_read(pilot)
        app.screen.query_one("#name", Input).value = "../evil"
        await click(pilot, "#add")
        assert app.queue.jobs() == []


async def test_run_on_the_simulator_and_watch_it_finish(tmp_path, mesh):
    app = make_app(tmp_path, sim_speed=40)  # about a second of knitting to watch
    job = app.queue.add(mesh, name="tube")
    async with app.run_test(size=SIZE) as pilot:
        assert not app.screen.query_one(SimulationBanner).has_class("-hidden")
        app.action_start_worker()  # what "w" runs (pilot.press would wait out the whole job)
        seen_knitting = []

        def progressed() -> bool:
            if app.queue.get(job.id).state is S.KNITTING:
                seen_knitting.append(text_of(app.screen.query_one("#job-detail", Label)))
            return app.queue.get(job.id).state is S.DONE

        await wait_for(pilot, progressed)
        assert any("course" in t and "ETA" in t for t in seen_knitting)
        await wait_for(pilot, lambda: app.snapshot.job(job.id).state is S.DONE)  # drawn
        await pilot.press("s")
        await wait_for(pilot, lambda: app.station_worker is None)
        panel = text_of(app.screen.query_one(MachinePanel))
        assert "no worker running" in panel
        await pilot.press("2")
        table = app.screen.query_one(DataTable)
        assert table.get_row_at(0)[2] == "done"
        await pilot.press("4")
        log = "\n".join(str(line.text) for line in app.screen.query_one("#log").lines)
        assert f"job {job.id} tube: done" in log


async def test_cancel_asks_first_and_then_cancels(tmp_path, mesh):
    app = make_app(tmp_path)
    job = app.queue.add(mesh, name="tube")
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "c")
        assert isinstance(app.screen, ConfirmDialog)
        await pilot.press("escape")
        assert app.queue.get(job.id).state is S.QUEUED
        await pilot.press("c")
        await click(pilot, "#yes")
        assert app.queue.get(job.id).state is S.CANCELLED
        assert app.screen.query_one("#cancel", Button).disabled  # nothing left to cancel
        assert not app.screen.query_one("#retry", Button).disabled


async def test_cancelling_a_knitting_job_warns_that_the_machine_stops(tmp_path, mesh):
    """(The running worker noticing a cancel is tested in test_worker_flow.py.)"""
    app = make_app(tmp_path)
    job = app.queue.add(mesh, name="tube")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        app.queue.transition(job.id, s, "test")
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "c")
        assert "the machine stops at the next course" in text_of(
            app.screen.query_one("#question", Label))
        await pilot.press("y")
        await pilot.pause()
        assert app.queue.get(job.id).state is S.CANCELLED


@pytest.mark.slow  # ~12 s on a loaded machine; the same path runs fast in test_worker_real.py
async def test_machine_fault_shows_pauses_and_retry_from_the_course(tmp_path, mesh):
    app = make_app(tmp_path, faults=FaultPlan(yarn_break_at=3))
    job = app.queue.add(mesh, name="tube")
    other = app.queue.add(mesh, name="other")
    async with app.run_test(size=SIZE) as pilot:
        app.action_start_worker()
        await wait_for(pilot, lambda: app.snapshot.paused and
                       app.queue.get(job.id).state is S.FAILED)
        panel = text_of(app.screen.query_one(MachinePanel))
        assert "PAUSED" in panel and "course 3" in panel
        assert str(app.screen.query_one("#toggle-pause", Button).label) == "Resume queue"
        await pilot.press("2")
        assert "PAUSED" in text_of(app.screen.query_one("#queue-state", Label))
        # planned ahead while tube knitted, but held back from the machine by the pause
        assert app.queue.get(other.id).state is S.PLANNED
        assert S.TRANSFERRING not in [h.new for h in app.queue.history(other.id)]
        await pilot.press("r")
        assert isinstance(app.screen, RetryDialog)
        assert app.screen.query_one("#course", Input).value == "3"
        await click(pilot, "#retry")
        assert app.queue.get(job.id).state is S.PLANNED
        assert app.queue.get(job.id).start_course == 3
        app.action_toggle_pause()  # what "p" runs: resume
        await wait_for(pilot, lambda: app.queue.get(other.id).state is S.DONE)
        assert app.queue.get(job.id).state is S.DONE
        assert not app.queue.paused


async def test_actions_follow_the_job_state(tmp_path, mesh):
    app = make_app(tmp_path)
    q = app.queue
    done = q.add(mesh, name="done")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING, S.DONE):
        q.transition(done.id, s, "test")
    q.add(mesh, name="waiting")
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2")
        screen = app.screen
        assert screen.selected().name == "done"
        assert screen.query_one("#cancel", Button).disabled
        assert screen.query_one("#retry", Button).disabled
        assert screen.query_one("#up", Button).disabled
        await pilot.press("c", "r")
        assert screen is app.screen  # no dialog for a disabled action
        await pilot.press("down")
        assert screen.selected().name == "waiting"
        assert not screen.query_one("#cancel", Button).disabled
        assert screen.query_one("#retry", Button).disabled
        await pilot.press("u")
        assert [j.name for j in q.jobs()] == ["waiting", "done"]


async def test_start_worker_disabled_without_a_factory(tmp_path):
    app = KnitStationApp(StationConfig(data_root=tmp_path / "d"), poll_interval=0.05)
    async with app.run_test(size=SIZE) as pilot:
        assert app.screen.query_one("#start-worker", Button).disabled
        await pilot.press("w")
        assert app.station_worker is None


async def test_planner_screen_shows_mesh_facts_and_loops(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("3")
        field = app.screen.query_one("#mesh", Input)
        field.value = str(DEMO_MESH)
        await pilot.press("tab", "shift+tab")  # focus back on the field
        field.focus()
        await pilot.press("enter")
        await wait_for(pilot, lambda: "vertices" in text_of(app.screen.query_one("#facts",
                                                                                 Static)))
        facts = text_of(app.screen.query_one("#facts", Static))
        assert "280 vertices, 520 faces" in facts and "loop 1: 20 v" in facts
        assert app.screen.query_one("#start", SelectionList).selected == [0]
        assert app.screen.query_one("#end", SelectionList).selected == [1]
        assert not app.screen.query_one("#run", Button).disabled
        assert app.screen.params() == PlanParams(start=(0,), end=(1,))


async def test_planner_screen_names_a_bad_mesh(tmp_path):
    bad = tmp_path / "closed.obj"
    bad.write_text("v 0 0 0\n")
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("3")
        app.screen.load(bad)
        await wait_for(pilot, lambda: "loading" not in text_of(
            app.screen.query_one("#facts", Static)))
        assert str(bad) in text_of(app.screen.query_one("#facts", Static))
        assert app.screen.query_one("#run", Button).disabled


async def test_job_progress_widget_draws_knitting_status(tmp_path, mesh):
    app = make_app(tmp_path)
    job = app.queue.add(mesh, name="tube")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        app.queue.transition(job.id, s, "test")
    async with app.run_test(size=SIZE) as pilot:
        snap = Snapshot(jobs=tuple(app.queue.jobs()), worker_pid=1,
                        status={"stage": "knitting", "job": {"id": job.id},
                                "course": 12, "courses": 48, "eta": 75.0})
        app.screen.query_one(JobProgress).show(snap)
        await pilot.pause()
        assert text_of(app.screen.query_one("#job-detail", Label)) == \
            "course 12 of 48   ETA 0:01:15"
        assert app.screen.query_one("#course-bar").progress == 12


async def test_add_job_dialog_carries_auto_pair_and_shows_bad_values(tmp_path, sleeve):
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "a")
        app.screen.query_one("#path", Input).value = str(sleeve)
        await click(pilot, "#choose")
        dialog = app.screen
        assert isinstance(dialog, AddJobDialog)
        await dialog_read(pilot)
        dialog.query_one("#course", Input).value = "0"
        await pilot.pause()
        assert "Course height (mm): 0 must be a positive number" in text_of(
            dialog.query_one("#course-error", Label))
        await click(pilot, "#add")
        assert app.queue.jobs() == [] and "Course height" in text_of(
            dialog.query_one("#error", Label))
        dialog.query_one("#course", Input).value = "3"
        dialog.query_one("#auto-pair", Checkbox).value = True
        dialog.query_one("#pair-source", Select).value = "knoppel"
        dialog.query_one("#time", Select).value = "auto"
        await click(pilot, "#add")
        [job] = app.queue.jobs()
        assert job.params.auto_pair and job.params.pair_source == "knoppel"
        assert job.params.time == "auto"
        assert job.params.course_height == 3.0 and job.params.strategy == "s1"


async def test_machine_panel_shows_the_job_planned_ahead(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE):
        panel = app.screen.query_one(MachinePanel)
        status = {"stage": "knitting", "job": {"id": 1, "name": "a"},
                  "plan_ahead": {"job": {"id": 2, "name": "sock"}, "plan_stage": "trace",
                                 "fraction": 0.5}}
        panel.show(Snapshot(worker_pid=123, status=status), "sim")
        assert "next     planning job 2 sock: trace 50%" in text_of(panel)
        panel.show(Snapshot(worker_pid=None, status=status), "sim")  # a stale status
        assert "planning job" not in text_of(panel)


async def test_add_job_dialog_takes_several_end_vertices_or_tips(tmp_path, sleeve):
    app = make_app(tmp_path)
    results = []
    async with app.run_test(size=SIZE) as pilot:
        for text, want in (("12,40", {"end_vertices": (12, 40), "end_vertex": None}),
                           ("tips", {"end_tips": True, "end_vertex": None}),
                           ("7", {"end_vertex": 7, "end_vertices": ()})):
            app.push_screen(AddJobDialog(sleeve), callback=results.append)
            await dialog_read(pilot)
            dialog = app.screen
            dialog.query_one("#end-vertex", Input).value = text
            await click(pilot, "#add")
            params = results[-1]["params"]
            assert params.end == ()
            for key, value in want.items():
                assert getattr(params, key) == value
        app.push_screen(AddJobDialog(sleeve))
        await dialog_read(pilot)
        dialog = app.screen
        dialog.query_one("#end-vertex", Input).value = "3,x"
        await pilot.pause()
        assert "must be vertex indices" in text_of(dialog.query_one("#end-vertex-error", Label))


async def test_shop_screen_lists_the_stations(tmp_path):
    from station.queue import StationInfo

    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        token = app.queue.register_station(StationInfo("knit-01", "host1", 1, "sim", 15, 540,
                                                       10))
        app.queue.register_station(StationInfo("knit-02", "host2", 2, "socket://m2:9000", 15,
                                               540, 10))
        app.queue.release_station("knit-01", token)
        await pilot.press("5")
        table = app.screen.query_one("#stations", DataTable)
        await wait_for(pilot, lambda: table.row_count == 2)
        rows = {table.get_row_at(i)[0]: table.get_row_at(i) for i in range(2)}
        assert rows["knit-01"][2] == "stopped" and rows["knit-02"][2] == "starting"
        assert rows["knit-02"][1] == "socket://m2:9000"
        assert "2 stations, 1 live" in str(app.screen.query_one("#shop-state", Label).render())


async def test_add_a_bundled_garment_from_the_picker(tmp_path):
    """The picker offers the garments: the mitten's mesh is made in the data root, the job
    dialog reads it and comes filled with its plan arguments (its tips, S2, its periods)."""
    from planner.garments import GARMENTS, make_garment

    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "a")
        picker = app.screen
        assert isinstance(picker, FilePickerDialog)
        assert picker.garments == tuple(GARMENTS)
        picker.query_one("#garment", Select).value = "mitten"
        await click(pilot, "#choose")
        await wait_for(pilot, lambda: isinstance(app.screen, AddJobDialog), what="job dialog")
        await dialog_read(pilot)
        dialog = app.screen
        built = make_garment("mitten")
        assert dialog.info.vertices == built.mesh.n_vertices
        assert dialog.query_one("#end-vertex", Input).value == ",".join(
            map(str, built.end_vertices))
        assert str(dialog.query_one("#strategy", Select).value) == "s2"
        await click(pilot, "#add")
        [job] = app.queue.jobs()
        assert job.params.strategy == "s2" and job.params.end_vertices == tuple(
            built.end_vertices)
        assert job.params.course_height == built.values["course_height"]
        assert (tmp_path / "data" / "garments").is_dir()
