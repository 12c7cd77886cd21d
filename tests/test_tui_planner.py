"""Planner screen with the real planner on the bundled sleeve: per-stage progress, terminal
previews of stripes and knit graph, the PNG path, and queueing the planned mesh; plus the
preview rasterisers' own checks."""

from __future__ import annotations

import time

import numpy as np
import pytest
from textual.widgets import Button, Checkbox, Label, Select

from planner.errors import InputError
from station.config import StationConfig
from station.data import DEMO_MESH
from station.stages import plan_folder
from station.tui.app import KnitStationApp
from station.tui.widgets.param_fields import ParamField
from station.tui.widgets.preview import graph_raster, stripe_raster, vertex_phase

SIZE = (120, 40)


async def test_run_the_planner_and_see_previews(tmp_path):
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), plan_run=plan_folder,
                         poll_interval=0.2)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("3")
        screen = app.screen
        screen.load(DEMO_MESH)
        await app.workers.wait_for_complete()
        await pilot.pause()
        screen.run_planner()
        deadline = time.monotonic() + 120
        while "PNG:" not in str(screen.query_one("#png", Label).render()):
            assert time.monotonic() < deadline
            await pilot.pause(0.1)
        stages = str(screen.query_one("#stages").render())
        for stage in ("load", "time", "solve course", "trace", "schedule", "dat"):
            assert stage in stages
        png = str(screen.query_one("#png", Label).render()).removeprefix("PNG: ")
        assert png.endswith("stripes.png") and (tmp_path / "data" / "plans" / "sleeve" /
                                               "stripes.png").is_file()
        assert screen.query_one("#stripes").border_title.startswith("Stripes")
        graph = str(screen.query_one("#graph").render())
        assert "▲ start row" in graph and "rows," in graph and "stitches" in graph
        assert not screen.query_one("#queue-it", Button).disabled
        await pilot.click("#queue-it")
        await pilot.pause()
        [job] = app.queue.jobs()
        assert job.params.start == (0,) and job.params.end == (1,)


def test_vertex_phase_integrates_the_form_along_edges():
    # a path 0 -> 1 -> 2 and a chord 0 -> 2: exact where the form is closed
    edges = np.array([[0, 1], [1, 2], [0, 2]])
    sigma = np.array([1.5, 2.0, 3.5])
    phi = vertex_phase(3, edges, sigma)
    assert np.allclose(phi[edges[:, 1]] - phi[edges[:, 0]], sigma)


def test_stripe_raster_fills_the_projection_with_face_bands():
    v = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    r = stripe_raster(v, f, np.array([1, 2]), 20, 10)
    assert set(np.unique(r)) <= {-1, 1, 2} and (r == 1).any() and (r == 2).any()
    assert (r >= 0).mean() > 0.8  # a square seen face-on covers its box


def test_graph_raster_marks_each_row():
    pos = np.array([[x, y, 0.0] for y in range(3) for x in range(5)])
    rows = [list(range(5 * y, 5 * y + 5)) for y in range(3)]
    r = graph_raster(pos, rows, 30, 10)
    assert set(np.unique(r)) == {-1, 0, 1, 2}


async def test_every_parameter_has_a_label_and_bad_values_are_named_beside_the_field(tmp_path):
    app = KnitStationApp(StationConfig(data_root=tmp_path / "data"), poll_interval=0.2)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("3")
        screen = app.screen
        labels = [str(f.query_one(".field-label", Label).render()) for f in
                  screen.query(ParamField)]
        assert labels == ["Course height (mm)", "Wale width (mm)", "Scale (mesh -> mm)"]
        screen.load(DEMO_MESH)
        await app.workers.wait_for_complete()
        await pilot.pause()
        screen.query_one("#course").value = "-2"
        screen.query_one("#wale").value = "four"
        await pilot.pause()
        course_err = screen.query_one("#course-error", Label)
        assert course_err.display and "Course height (mm): -2 must be a positive" in str(
            course_err.render())
        assert "'four' is not a number" in str(screen.query_one("#wale-error").render())
        assert not screen.query_one("#scale-error").display
        with pytest.raises(InputError, match="Course height"):
            screen.params()
        screen.query_one("#course").value = "3"
        screen.query_one("#wale").value = "5"
        await pilot.pause()
        assert not course_err.display
        screen.query_one("#start").deselect_all()
        with pytest.raises(InputError, match="start loops: choose at least one"):
            screen.params()
        assert "choose at least one" in str(screen.query_one("#start-error").render())
        screen.query_one("#start").select(1)
        with pytest.raises(InputError, match="loop 1 is also a start loop"):
            screen.params()
        screen.query_one("#start").deselect(1)
        screen.query_one("#start").select(0)
        screen.query_one("#strategy", Select).value = "s2"
        screen.query_one("#auto-pair", Checkbox).value = True
        with pytest.raises(InputError, match="auto-pair"):
            screen.params()
        screen.query_one("#strategy", Select).value = "s1"
        screen.query_one("#pair-source", Select).value = "knoppel"
        screen.query_one("#time", Select).value = "distance"
        p = screen.params()
        assert (p.course_height, p.wale_width, p.start, p.end) == (3.0, 5.0, (0,), (1,))
        assert p.auto_pair and p.pair_source == "knoppel" and p.strategy == "s1"
        assert p.time == "distance"
