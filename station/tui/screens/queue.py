"""Queue screen: jobs in order; add (file picker), reorder, cancel, retry, pause/resume.

Which actions are offered follows the selected job's state (``check_action``): cancel only for
a cancellable job, retry only for a failed / cancelled / interrupted one, moving only for a job
still to run. Cancel asks first.
"""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.screen import Screen
from textual.widgets import Button, DataTable, Footer, Header, Label

from planner.errors import KnitStationError
from station.jobs import TERMINAL, Job
from station.jobs.state import CANCELLABLE, RETRYABLE
from station.tui.screens.dialogs import (
    AddJobDialog,
    ConfirmDialog,
    FilePickerDialog,
    RetryDialog,
)
from station.tui.snapshot import Snapshot

COLUMNS = ("id", "name", "state", "prio", "copies", "course", "reason")


class QueueScreen(Screen):
    BINDINGS = [
        Binding("a", "add", "Add"),
        Binding("u", "move(-1)", "Up"),
        Binding("d", "move(1)", "Down"),
        Binding("c", "cancel_job", "Cancel"),
        Binding("r", "retry", "Retry"),
        Binding("p", "app.toggle_pause", "Pause/Resume"),
    ]

    def compose(self) -> ComposeResult:
        yield Header()
        yield Label("", id="queue-state")
        yield DataTable(id="jobs", cursor_type="row", zebra_stripes=True)
        with Horizontal(classes="buttons"):
            yield Button("Add", id="add", variant="primary")
            yield Button("Up", id="up")
            yield Button("Down", id="down")
            yield Button("Cancel job", id="cancel", variant="error")
            yield Button("Retry", id="retry")
            yield Button("Pause queue", id="pause")
        yield Footer()

    def on_mount(self) -> None:
        self.query_one(DataTable).add_columns(*COLUMNS)
        self.watch(self.app, "snapshot", self.show, init=True)

    # -- drawing ------------------------------------------------------------------------------

    def selected(self) -> Job | None:
        table = self.query_one(DataTable)
        if table.row_count == 0:
            return None
        key = table.coordinate_to_cell_key(table.cursor_coordinate).row_key
        return self.app.snapshot.job(int(key.value))

    def show(self, snap: Snapshot) -> None:
        if snap.jobs != getattr(self, "_shown", None):
            self._fill(snap)
        state = f"PAUSED: {snap.pause_reason}" if snap.paused else "running"
        self.query_one("#queue-state", Label).update(f"Queue {state} - {len(snap.jobs)} job(s)")
        self.query_one("#pause", Button).label = "Resume queue" if snap.paused else "Pause queue"
        self._enable()

    def _fill(self, snap: Snapshot) -> None:
        self._shown = snap.jobs
        table = self.query_one(DataTable)
        keep = self.selected()
        table.clear()
        for j in snap.jobs:
            course = f"{j.last_course}/{j.total_courses}" if j.total_courses else "-"
            table.add_row(str(j.id), j.name, j.state.value, str(j.priority),
                          f"{j.copies_done}/{j.copies}", course, j.reason[:60], key=str(j.id))
        if keep is not None and snap.job(keep.id) is not None:
            table.move_cursor(row=table.get_row_index(str(keep.id)))

    def _enable(self) -> None:
        for action, button in (("move", "#up"), ("move", "#down"), ("cancel_job", "#cancel"),
                               ("retry", "#retry")):
            self.query_one(button, Button).disabled = not self.check_action(action, ())
        self.refresh_bindings()

    @on(DataTable.RowHighlighted)
    def _highlighted(self) -> None:
        self._enable()

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        job = self.selected()
        if action == "cancel_job":
            return job is not None and job.state in CANCELLABLE
        if action == "retry":
            return job is not None and job.state in RETRYABLE
        if action == "move":
            return job is not None and job.state not in TERMINAL
        return True

    # -- actions ------------------------------------------------------------------------------

    def _do(self, fn, *args, **kw) -> None:
        try:
            fn(*args, **kw)
        except KnitStationError as exc:
            self.notify(str(exc), title="Queue", severity="error", timeout=8)
        self.app.refresh_snapshot()

    @on(Button.Pressed, "#add")
    def action_add(self) -> None:
        def added(kwargs: dict | None) -> None:
            if kwargs:
                self._do(self.app.queue.add, **kwargs)

        def picked(path: Path | None) -> None:
            if path is not None:
                self.app.push_screen(AddJobDialog(path), added)

        self.app.push_screen(FilePickerDialog(self.app.browse_root), picked)

    @on(Button.Pressed, "#up")
    def _up(self) -> None:
        self.action_move(-1)

    @on(Button.Pressed, "#down")
    def _down(self) -> None:
        self.action_move(1)

    def action_move(self, offset: int) -> None:
        job = self.selected()
        if job is not None:
            self._do(self.app.queue.move, job.id, offset)

    @on(Button.Pressed, "#cancel")
    def action_cancel_job(self) -> None:
        job = self.selected()
        if job is None or job.state not in CANCELLABLE:
            return

        def answered(yes: bool | None) -> None:
            if yes:
                self._do(self.app.queue.cancel, job.id)

        what = " (the machine stops at the next course)" if job.state.value == "knitting" else ""
        self.app.push_screen(ConfirmDialog(f"Cancel job {job.id} {job.name}{what}?",
                                           yes="Cancel job"), answered)

    @on(Button.Pressed, "#retry")
    def action_retry(self) -> None:
        job = self.selected()
        if job is None or job.state not in RETRYABLE:
            return

        def answered(course: int | None) -> None:
            if course is not None:
                self._do(self.app.queue.retry, job.id, from_course=course or None)

        self.app.push_screen(RetryDialog(job), answered)

    @on(Button.Pressed, "#pause")
    def _pause(self) -> None:
        self.app.action_toggle_pause()
