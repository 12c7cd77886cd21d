"""The stick in the operator UI (Textual Pilot, a temporary folder as the stick): the machine
screen shows a stick port as such, *Export to stick* and *Mark knitted* on the queue screen, the
job detail says where and when a job was exported, and the UI's own worker exports to it."""

from __future__ import annotations

from pathlib import Path

from test_tui_flows import SIZE, wait_for
from test_worker_real import encode_sample_tube
from textual.widgets import Button, DataTable, Input, Label

from station.config import StationConfig
from station.jobs import JobState
from station.queue import JobQueue
from station.stages import InlinePlanRunner
from station.stick.manifest import MANIFEST, read_manifest
from station.stick.port import DrivePort
from station.tui.app import KnitStationApp
from station.tui.screens.export_dialog import ExportDialog
from station.tui.widgets.stick_panel import StickPanel
from station.worker import Worker, WorkerOptions

S = JobState


def planned(q: JobQueue, mesh: Path, name: str) -> int:
    job = q.add(mesh, name=name)
    q.transition(job.id, S.PLANNING, "test")
    from station.stages import PlanRequest

    folder = q.folder(job)
    outcome = encode_sample_tube(PlanRequest(folder=folder, mesh=folder / job.mesh,
                                             params=job.params, profile=None,
                                             job_name=name), lambda *a: None)
    q.transition(job.id, S.PLANNED, "test", artefacts=outcome.artefacts,
                 total_courses=outcome.total_courses)
    return job.id


def stick_app(tmp_path: Path, port: str, worker: bool = False) -> KnitStationApp:
    cfg = StationConfig(data_root=tmp_path / "data", machine_port=port)

    def factory(queue: JobQueue) -> Worker:
        return Worker(queue, plan=encode_sample_tube, runner=InlinePlanRunner(),
                      connect=lambda: DrivePort(port),
                      options=WorkerOptions(poll_seconds=0.02, status_interval=0.02))

    return KnitStationApp(cfg, worker_factory=factory if worker else None, poll_interval=0.1,
                          browse_root=tmp_path)


def panel_text(app) -> str:
    return str(app.screen.query_one(StickPanel).render())


async def test_machine_screen_shows_the_stick_mounted_or_not(tmp_path, mesh):
    stick = tmp_path / "stick"
    app = stick_app(tmp_path, f"folder://{stick}")
    async with app.run_test(size=SIZE) as pilot:
        panel = app.screen.query_one(StickPanel)
        assert panel.display and "not mounted" in panel_text(app)
        assert "does not exist" in panel_text(app)
        stick.mkdir()
        planned(app.queue, mesh, "sock")
        from station.stick.jobs import export_job

        export_job(app.queue, 1, stick, require_mount=False)
        await wait_for(pilot, lambda: "sock-1.dat" in panel_text(app), timeout=5)
        text = panel_text(app)
        assert "stick mounted" in text and "free of" in text and "1 file(s)" in text
        assert "job 1 sock" in text


async def test_no_stick_panel_for_a_machine_port(tmp_path):
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1)
    async with app.run_test(size=SIZE):
        assert not app.screen.query_one(StickPanel).display


def app_with_planned_job(tmp_path: Path, mesh: Path) -> tuple[Path, KnitStationApp, int]:
    """An empty stick folder, an app whose machine is that stick, one planned job."""
    stick = tmp_path / "stick"
    stick.mkdir()
    app = stick_app(tmp_path, f"folder://{stick}")
    return stick, app, planned(app.queue, mesh, "sock")


async def test_export_to_stick_then_mark_knitted_from_the_queue_screen(tmp_path, mesh):
    stick, app, job_id = app_with_planned_job(tmp_path, mesh)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2")
        await pilot.pause()
        screen = app.screen
        assert screen.query_one("#knitted", Button).disabled
        assert not screen.query_one("#export", Button).disabled
        await pilot.press("x")
        await wait_for(pilot, lambda: isinstance(app.screen, ExportDialog))
        assert app.screen.query_one("#folder", Input).value == str(stick)
        await pilot.click("#export")
        await wait_for(pilot, lambda: app.queue.get(job_id).state is S.EXPORTED)
        entry = read_manifest(stick)[0]
        assert entry.name == "sock-1.dat" and entry.job == job_id
        dat = app.queue.folder(app.queue.get(job_id)) / "program.dat"
        assert (stick / "sock-1.dat").read_bytes() == dat.read_bytes()
        detail = screen.query_one("#export-detail", Label)
        await wait_for(pilot, lambda: "exported as sock-1.dat" in str(detail.render()))
        assert f"to {stick} at 20" in str(detail.render())
        assert not screen.query_one("#knitted", Button).disabled
        await pilot.press("k")
        await pilot.click("#yes")
        await wait_for(pilot, lambda: app.queue.get(job_id).state is S.DONE)
        assert "marked in the UI" in app.queue.get(job_id).reason


async def test_export_dialog_refuses_a_missing_folder_and_writes_nothing(tmp_path, mesh):
    stick, app, job_id = app_with_planned_job(tmp_path, mesh)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "x")
        await wait_for(pilot, lambda: isinstance(app.screen, ExportDialog))
        app.screen.query_one("#folder", Input).value = str(tmp_path / "gone")
        await pilot.click("#export")
        await pilot.pause()
        assert isinstance(app.screen, ExportDialog)
        assert "does not exist" in str(app.screen.query_one("#error", Label).render())
        await pilot.press("escape")
    assert app.queue.get(job_id).state is S.PLANNED and list(stick.iterdir()) == []


async def test_the_uis_own_worker_exports_to_the_stick(tmp_path, mesh):
    stick = tmp_path / "stick"
    stick.mkdir()
    app = stick_app(tmp_path, f"folder://{stick}", worker=True)
    job = app.queue.add(mesh, name="glove")
    async with app.run_test(size=SIZE) as pilot:
        app.action_start_worker()
        await wait_for(pilot, lambda: app.queue.get(job.id).state is S.EXPORTED)
        assert sorted(p.name for p in stick.iterdir()) == ["glove-1.dat", MANIFEST]
        await wait_for(pilot, lambda: "glove-1.dat" in panel_text(app), timeout=5)
        await pilot.press("2")
        table = app.screen.query_one(DataTable)
        await wait_for(pilot, lambda: table.row_count == 1)
        assert "exported as glove-1.dat" in str(app.screen.query_one("#export-detail",
                                                                      Label).render())
        await pilot.press("1", "s")  # stop the worker from the machine screen
        await wait_for(pilot, lambda: app.station_worker is None)


async def test_a_failed_export_is_shown_and_the_job_stays_planned(tmp_path, mesh):
    stick, app, job_id = app_with_planned_job(tmp_path, mesh)
    (stick / "sock-1.dat").write_bytes(b"someone else's program")
    shown = []
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2")
        await pilot.pause()
        app.screen.notify = lambda message, **kw: shown.append((message, kw))
        await pilot.press("x")
        await wait_for(pilot, lambda: isinstance(app.screen, ExportDialog))
        await pilot.click("#export")
        await wait_for(pilot, lambda: shown)
    (message, kw), = shown
    assert "another --name or pass --replace" in message and kw["severity"] == "error"
    assert app.queue.get(job_id).state is S.PLANNED
    assert (stick / "sock-1.dat").read_bytes() == b"someone else's program"
