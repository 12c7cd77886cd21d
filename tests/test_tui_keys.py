"""Safe keys: a screen that expects typing gives its field the focus, and typed letters and
digits are the field's (no screen switch, no action); Escape leaves the field and the keys
work again; F1-F4 switch screens from inside a field; starting the worker needs its button
or w with a confirmation, and a stray Enter starts nothing."""

from __future__ import annotations

from textual.widgets import Input
from tui_helpers import to_knitting, wait_for

from planner.errors import InputError
from station.config import StationConfig
from station.tui.app import KnitStationApp
from station.tui.notify import StationEvent
from station.tui.screens.dialogs import ConfirmDialog
from station.tui.screens.machine import MachineScreen
from station.tui.screens.planner import PlannerScreen
from station.tui.screens.queue import QueueScreen

SIZE = (80, 24)


class CountingFactory:
    """A worker factory that only counts how often the app asked for a worker."""

    def __init__(self):
        self.calls = 0

    def __call__(self, queue):
        self.calls += 1
        raise InputError("test factory: there is no machine here")  # shown, then nothing


def make_app(tmp_path, factory=None) -> KnitStationApp:
    return KnitStationApp(StationConfig(data_root=tmp_path / "data"), worker_factory=factory,
                          poll_interval=0.05, browse_root=tmp_path)


async def test_typed_digits_and_letters_stay_in_the_planner_field(tmp_path):
    app = make_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("3")
        field = app.screen.query_one("#mesh", Input)
        assert app.screen.focused is field  # the screen expects a mesh path
        await pilot.press(*"mesh2-a4.obj")
        assert isinstance(app.screen, PlannerScreen) and field.value == "mesh2-a4.obj"
        app.banner = StationEvent("done", 1, "a", "knitted")
        await pilot.press("b")  # the banner's key is a letter: the field's while typing
        assert app.banner is not None and field.value == "mesh2-a4.objb"
        await pilot.press("escape")
        assert app.screen.focused is None
        await pilot.press("b")
        assert app.banner is None
        await pilot.press("2")
        assert isinstance(app.screen, QueueScreen)
        await pilot.press("3")
        assert not isinstance(app.screen.focused, Input)  # given once, not forced back
        app.screen.query_one("#mesh", Input).focus()
        await pilot.press("f1")  # from inside a field
        assert isinstance(app.screen, MachineScreen)


async def test_a_stray_enter_starts_nothing_and_w_asks_first(tmp_path):
    factory = CountingFactory()
    app = make_app(tmp_path, factory)
    async with app.run_test(size=SIZE) as pilot:
        assert app.screen.focused is None  # no button holds the focus on the machine screen
        await pilot.press("enter", "tab", "enter")
        assert factory.calls == 0 and isinstance(app.screen, MachineScreen)
        await pilot.press("w")
        assert isinstance(app.screen, ConfirmDialog)
        await pilot.press("enter")  # "No" has the focus
        assert factory.calls == 0 and isinstance(app.screen, MachineScreen)
        await pilot.press("w", "escape")
        assert factory.calls == 0
        await pilot.press("w", "y")
        await wait_for(pilot, lambda: factory.calls == 1, what="start asked")


async def test_queue_letter_keys_do_nothing_while_a_dialog_field_is_typed_in(tmp_path, mesh):
    app = make_app(tmp_path)
    app.queue.add(mesh, name="tube")
    async with app.run_test(size=SIZE) as pilot:
        await pilot.press("2", "a")  # the file picker: its path field has the focus
        await pilot.press(*"pcardu")
        assert app.screen.query_one("#path", Input).value == "pcardu"
        assert not app.queue.paused and [j.state.value for j in app.queue.jobs()] == ["queued"]
        await pilot.press("escape")
        assert isinstance(app.screen, QueueScreen)
        await pilot.press("p")
        assert app.queue.paused


class StubWorker:
    """Stands in for the embedded worker's stop switch (the key's path only)."""

    stopping = False

    def __init__(self):
        self.stops = []

    def request_stop(self, reason):
        self.stops.append(reason)


async def test_stopping_the_worker_while_a_job_knits_asks_first(tmp_path, mesh):
    from station.tui.snapshot import Snapshot

    app = make_app(tmp_path)
    job = app.queue.add(mesh, name="tube")
    to_knitting(app.queue, job.id)
    async with app.run_test(size=SIZE) as pilot:
        worker = app.station_worker = StubWorker()
        app.snapshot = Snapshot(jobs=tuple(app.queue.jobs()), worker_pid=1,
                                status={"job": {"id": job.id}, "course": 12,
                                        "link": {"state": "knitting"}})
        await pilot.pause()
        await pilot.press("s")
        assert isinstance(app.screen, ConfirmDialog)
        assert "knitting stops at course 12" in str(app.screen.query_one("#question").render())
        await pilot.press("enter")  # No
        assert worker.stops == []
        await pilot.press("s", "y")
        assert worker.stops == ["stopped from the UI"]
