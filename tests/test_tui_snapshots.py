"""SVG snapshots of the main screens and the job dialog at 80x24 (the operator's terminal,
which everything must fit) and 160x45 (pytest-textual-snapshot). Regenerate deliberately with
``pytest tests/test_tui_snapshots.py --snapshot-update`` after a layout change, and look at
the SVGs before committing them."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from textual.widgets import Input

from station.config import StationConfig
from station.data import DEMO_MESH
from station.jobs import JobState
from station.tui.app import KnitStationApp
from station.tui.screens.dialogs import AddJobDialog

S = JobState
SIZES = pytest.mark.parametrize("size", [(80, 24), (160, 45)], ids=["80x24", "160x45"])


def app_with_jobs(tmp_path: Path, monkeypatch) -> KnitStationApp:
    monkeypatch.chdir(tmp_path)
    Path("tube.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1,
                         browse_root=tmp_path)
    q = app.queue
    done = q.add("tube.obj", name="sleeve-a")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        q.transition(done.id, s, "step")
    q.update(done.id, total_courses=48, last_course=48)
    q.transition(done.id, S.DONE, "knitted 48 courses in 61.0 s")
    failed = q.add("tube.obj", name="sleeve-b", copies=2)
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        q.transition(failed.id, s, "step")
    q.update(failed.id, total_courses=48, last_course=17)
    q.transition(failed.id, S.FAILED, "machine fault at course 17: yarn break")
    q.add("tube.obj", name="sock")
    q.pause("job 2 sleeve-b: machine fault at course 17")
    return app


@SIZES
def test_machine_screen(snap_compare, tmp_path, monkeypatch, size):
    assert snap_compare(app_with_jobs(tmp_path, monkeypatch), terminal_size=size)


@SIZES
def test_queue_screen(snap_compare, tmp_path, monkeypatch, size):
    assert snap_compare(app_with_jobs(tmp_path, monkeypatch), terminal_size=size,
                        press=["2", "down"])


@SIZES
def test_planner_screen_with_the_demo_mesh(snap_compare, tmp_path, monkeypatch, size):
    app = app_with_jobs(tmp_path, monkeypatch)

    async def load(pilot) -> None:
        await pilot.press("3")
        screen = app.screen
        screen.query_one("#mesh").value = "sleeve.obj"
        screen.load(DEMO_MESH)
        await app.workers.wait_for_complete()
        await pilot.pause()
        screen.query_one("#mesh").value = "sleeve.obj"  # a fixed path text for the picture
        screen.set_focus(None)

    assert snap_compare(app, terminal_size=size, run_before=load)


@SIZES
def test_add_job_dialog(snap_compare, tmp_path, monkeypatch, size):
    app = app_with_jobs(tmp_path, monkeypatch)
    shutil.copy(DEMO_MESH, tmp_path / "sleeve.obj")

    async def open_dialog(pilot) -> None:
        await pilot.press("2")
        app.push_screen(AddJobDialog(Path("sleeve.obj")))
        await pilot.pause()
        await app.screen.workers.wait_for_complete()
        await pilot.pause()
        app.screen.query_one("#end").value = "5"  # a loop the mesh does not have
        for field in app.screen.query(Input):
            field.cursor_blink = False  # a blinking cursor makes the picture differ by time
        await pilot.pause()

    assert snap_compare(app, terminal_size=size, run_before=open_dialog)
