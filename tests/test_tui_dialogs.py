"""Dialogs that fit: centred and bordered (not full-screen), the body scrolls so the buttons
stay on a 24-row screen, Enter submits and Escape cancels, long texts wrap. The job dialog
reads the mesh first: its loops and tips are listed; a loop or vertex it does not have, a
period that is not a positive number or a mesh that cannot be read is refused beside the
field and nothing is queued."""

from __future__ import annotations

import pytest
from textual.widgets import Button, Input, Label
from tui_helpers import click, dialog_read, text_of, two_loop_mesh, wait_for

from station.config import StationConfig
from station.tui.app import KnitStationApp
from station.tui.screens.dialogs import AddJobDialog, ConfirmDialog

SMALL, BIG = (80, 24), (160, 45)


def make_app(tmp_path) -> KnitStationApp:
    return KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.1,
                          browse_root=tmp_path)


@pytest.mark.parametrize("size", [SMALL, (80, 16)])
async def test_a_dialog_is_centred_bordered_and_its_buttons_are_on_screen(tmp_path, size):
    app = make_app(tmp_path)
    mesh = two_loop_mesh(tmp_path)
    async with app.run_test(size=size) as pilot:
        app.push_screen(AddJobDialog(mesh))
        await dialog_read(pilot)
        box = app.screen.query_one("#dialog").region
        assert box.width < size[0] and box.height <= size[1]
        assert abs(box.x - (size[0] - box.right)) <= 1  # centred across
        assert app.screen.query_one("#dialog").styles.border_top[0] == "thick"
        for wid in ("#add", "#cancel"):
            r = app.screen.query_one(wid, Button).region
            assert r.height > 0 and r.bottom <= size[1] and r.y >= box.y, (wid, r)
        body = app.screen.query_one("#body")
        if size[1] < 24:
            assert body.max_scroll_y > 0  # the form scrolls; the buttons stay put
        field = app.screen.query_one("#time")  # the last field can be reached
        body.scroll_to_widget(field, animate=False)
        await pilot.pause()
        r = field.region
        assert r.height > 0 and body.region.contains_region(r), (r, body.region)


async def test_a_long_question_wraps_and_escape_cancels(tmp_path):
    app = make_app(tmp_path)
    answers = []
    question = "Abort job 7 a-very-long-sleeve-name at course 1234? " + "word " * 40
    async with app.run_test(size=SMALL) as pilot:
        app.push_screen(ConfirmDialog(question, yes="Abort job"), answers.append)
        await pilot.pause()
        label = app.screen.query_one("#question", Label)
        assert label.region.height >= 3 and label.region.width < SMALL[0]
        assert "word" in text_of(label).splitlines()[-1]  # wrapped, not cut
        await pilot.press("escape")
        assert answers == [False]


async def test_enter_submits_the_job_dialog(tmp_path):
    app = make_app(tmp_path)
    mesh = two_loop_mesh(tmp_path)
    results = []
    async with app.run_test(size=BIG) as pilot:
        app.push_screen(AddJobDialog(mesh), results.append)
        await dialog_read(pilot)
        assert "loop 0: 20 v" in text_of(app.screen.query_one("#mesh-facts"))
        assert isinstance(app.screen.focused, Input)
        await pilot.press("enter")
        await wait_for(pilot, lambda: results != [], what="submitted")
        assert results[0]["params"].start == (0,) and results[0]["params"].end == (1,)


async def test_bad_values_are_refused_beside_the_field_and_nothing_is_queued(tmp_path):
    app = make_app(tmp_path)
    mesh = two_loop_mesh(tmp_path)
    results = []
    async with app.run_test(size=BIG) as pilot:
        app.push_screen(AddJobDialog(mesh), results.append)
        await dialog_read(pilot)
        dialog = app.screen
        for wid, value, message in (
                ("end", "5", "end loops: no loop 5 on this mesh (loops: 0, 1)"),
                ("start", "0,9", "start loops: no loop 9 on this mesh (loops: 0, 1)"),
                ("end-vertex", "280", "end vertices: no vertex 280 on this mesh (vertices "
                                      "0..279)"),
                ("course", "-1", "Course height (mm): -1 must be a positive number"),
                ("wale", "x", "Wale width (mm): 'x' is not a number")):
            dialog.query_one(f"#{wid}", Input).value = value
            await pilot.pause()
            assert message in text_of(dialog.query_one(f"#{wid}-error", Label))
            await click(pilot, "#add")
            assert results == [] and isinstance(app.screen, AddJobDialog)
            assert message in text_of(dialog.query_one("#error", Label))
            dialog.query_one(f"#{wid}", Input).value = {"end": "1", "start": "0",
                                                        "end-vertex": "", "course": "4",
                                                        "wale": "4"}[wid]
            await pilot.pause()
        await click(pilot, "#add")
        assert len(results) == 1
    assert app.queue.jobs() == []  # the dialog only answers; the caller queues


async def test_a_mesh_that_cannot_be_read_is_named_and_add_stays_off(tmp_path):
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    app = make_app(tmp_path)
    async with app.run_test(size=SMALL) as pilot:
        await pilot.press("2")
        app.push_screen(AddJobDialog(bad))
        await dialog_read(pilot)
        assert "cannot read the mesh" in text_of(app.screen.query_one("#mesh-facts"))
        assert app.screen.query_one("#add", Button).disabled
        await pilot.press("enter")  # Enter in a field: refused too
        assert isinstance(app.screen, AddJobDialog)
        assert "cannot read the mesh" in text_of(app.screen.query_one("#error", Label))
        assert app.queue.jobs() == []
