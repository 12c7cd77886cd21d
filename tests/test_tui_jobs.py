"""Jobs an operator can act on: Enter on a queue row opens the job's detail view (the whole
reason, parameters, history, figures, previews of its plan); a failed job's parameters can be
edited there or from the queue (e), and saving sends it back to be planned again; a job that
is knitting cannot be edited. Finished and failed jobs ring the bell, raise a banner on every
screen and run the configured notify command."""

from __future__ import annotations

import os
import sys

from textual.widgets import Input
from tui_helpers import click, dialog_read, text_of, to_knitting, two_loop_mesh, wait_for

from planner.pipeline import PlanParams
from station.commands.ui import build_app
from station.config import StationConfig
from station.jobs import JobState
from station.tui.app import KnitStationApp
from station.tui.screens.dialogs import AddJobDialog
from station.tui.screens.job_detail import JobDetailScreen
from station.tui.screens.queue import QueueScreen
from station.tui.widgets.banner import NotifyBanner

S = JobState
SIZE = (80, 24)
LONG = "planning failed: " + "the wale index on face 17 is not an integer, " * 4 + "end"


def failed_job(app, mesh, name="sleeve"):
    job = app.queue.add(mesh, name=name, params=PlanParams(start=(0,), end=(1,)))
    app.queue.transition(job.id, S.PLANNING, "test")
    return app.queue.transition(job.id, S.FAILED, LONG)


async def test_enter_opens_the_detail_view_with_the_whole_reason_and_history(tmp_path):
    mesh = two_loop_mesh(tmp_path)
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1)
    job = failed_job(app, mesh)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "enter")
        assert isinstance(app.screen, JobDetailScreen)
        summary = " ".join(text_of(app.screen.query_one("#summary")).split())
        assert " ".join(LONG.split()) in summary  # the whole reason, wrapped, not cut
        assert "start          0" in text_of(app.screen.query_one("#params"))
        history = text_of(app.screen.query_one("#history"))
        assert "queued -> planning" in history and "planning -> failed" in history
        mesh_preview = text_of(app.screen.query_one("#stripes"))  # the mesh, not planned yet
        assert "▲ start loops" in mesh_preview and "280 vertices" in mesh_preview
        assert "▲" in "".join(mesh_preview.splitlines()[:14])
        await pilot.press("escape")
        assert isinstance(app.screen, QueueScreen)
        assert app.queue.get(job.id).state is S.FAILED


async def test_edit_a_failed_job_and_it_is_planned_again(tmp_path):
    mesh = two_loop_mesh(tmp_path)
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1)
    job = failed_job(app, mesh)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "e")
        assert isinstance(app.screen, AddJobDialog)
        await dialog_read(pilot)
        dialog = app.screen
        assert dialog.query_one("#course", Input).value == "4"
        dialog.query_one("#course", Input).value = "6"
        dialog.query_one("#end", Input).value = "7"
        await pilot.pause()
        await click(pilot, "#add")
        assert isinstance(app.screen, AddJobDialog)  # loop 7: refused, nothing changed
        assert app.queue.get(job.id).params.course_height == 4.0
        dialog.query_one("#end", Input).value = "1"
        await pilot.pause()
        await click(pilot, "#add")
        edited = app.queue.get(job.id)
        assert edited.state is S.QUEUED and edited.params.course_height == 6.0
        assert "parameters edited" in edited.reason


async def test_a_knitting_job_cannot_be_edited(tmp_path, mesh):
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1)
    job = app.queue.add(mesh, name="tube")
    to_knitting(app.queue, job.id)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2")
        assert app.screen.enabled("edit", ()) is False
        await pilot.press("e")
        assert isinstance(app.screen, QueueScreen)


async def test_the_detail_view_of_a_planned_job_shows_its_previews(tmp_path):
    mesh = two_loop_mesh(tmp_path, "sleeve.obj")
    cfg = StationConfig(data_root=tmp_path / "data", sim_speed=0, poll_seconds=0.05)
    app = build_app(cfg)
    job = app.queue.add(mesh, params=PlanParams(start=(0,), end=(1,)))
    async with app.run_test(size=(120, 60)) as pilot:
        app.action_start_worker()
        await wait_for(pilot, lambda: app.queue.get(job.id).state is S.DONE, timeout=120,
                       what="done")
        await pilot.press("2", "enter")
        screen = app.screen
        assert isinstance(screen, JobDetailScreen)
        assert "▲ start" in text_of(screen.query_one("#stripes"))
        graph = text_of(screen.query_one("#graph"))
        assert "▲ start row" in graph and "stitches" in graph
        figures = text_of(screen.query_one("#figures"))
        assert "courses" in figures
        # what the plan report says of the fabric (station.tui.report_lines), no raw dicts
        assert "even stitches" in figures and "time function  " in figures and "(auto: " in figures
        assert "knit check     knittable" in figures and "peer check     peer accepts" in figures
        assert "histogram" not in figures and "{" not in figures


async def test_done_and_fault_ring_raise_a_banner_and_run_the_hook(tmp_path, mesh):
    out = tmp_path / "events.txt"
    hook = f'{sys.executable} -c "import os; open({str(out)!r}, \'a\').write(' \
           'os.environ[\'KNIT_STATION_EVENT\'] + \' \' + os.environ[\'KNIT_STATION_JOB_ID\'] ' \
           '+ \'\\n\')"'
    cfg = StationConfig(data_root=tmp_path / "data", notify_command=hook)
    app = KnitStationApp(cfg, poll_interval=0.05)
    a, b = app.queue.add(mesh, name="a"), app.queue.add(mesh, name="b")
    bells = []
    app.bell = lambda: bells.append(1)
    async with app.run_test(size=SIZE) as pilot:
        for count, (job, end, why) in enumerate(
                ((a, S.DONE, "knitted 10 courses"),
                 (b, S.FAILED, "machine fault at course 4: yarn break")), start=1):
            to_knitting(app.queue, job.id)
            app.queue.transition(job.id, end, why)
            await wait_for(pilot, lambda n=count: len(app.notified) == n,
                           what=f"{end.value} noticed")
        assert len(bells) == 2
        banner = app.screen.query_one(NotifyBanner)
        assert banner.has_class("-shown") and banner.has_class("-fault")
        assert "MACHINE FAULT: job 2 b" in text_of(banner)
        await pilot.press("2")
        assert app.screen.query_one(NotifyBanner).has_class("-shown")  # on every screen
        await pilot.press("b")
        assert not app.screen.query_one(NotifyBanner).has_class("-shown")
        await pilot.press("1")  # dismissed on the queue screen: gone on the others too
        assert not app.screen.query_one(NotifyBanner).has_class("-shown")
        await wait_for(pilot, lambda: out.is_file() and len(out.read_text().split("\n")) >= 3,
                       what="hook ran twice")
    assert out.read_text().split("\n")[:2] == ["done 1", "fault 2"]
    errors = [e.message for e in app.queue.logs(after=0) if e.level == "error"]
    assert any("MACHINE FAULT: job 2 b" in m for m in errors)
    assert os.environ.get("KNIT_STATION_EVENT") is None  # the UI's own environment untouched
