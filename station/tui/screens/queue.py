"""Queue screen: jobs in order; add (file picker, then the job dialog), open a job's detail
view (Enter), edit a queued or failed job's parameters, reorder, cancel, retry, pause/resume.

Which actions are offered follows the selected job's state (``enabled``): cancel only for a
cancellable job, retry only for a failed / cancelled / interrupted one (an exported one: export
it again), edit for a queued or ended one, moving only for a job still to run, export to stick
for a job with a program, mark knitted for an exported one. Cancel and mark knitted ask first.
The line under the table shows where and when the selected job was last exported. While a job
knits only its row's cells change, so the table is updated in place, not rebuilt.
"""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Button, DataTable, Header, Label

from planner.errors import KnitStationError
from planner.text import plural
from station.jobs import TERMINAL, Job, JobState
from station.jobs.state import CANCELLABLE, RETRYABLE
from station.queue import JobQueue
from station.tui.screens.base import StationScreen, station_footer
from station.tui.screens.dialogs import AddJobDialog, ConfirmDialog, FilePickerDialog
from station.tui.screens.export_dialog import ExportDialog
from station.tui.screens.job_actions import edit_job, retry_job
from station.tui.screens.job_detail import JobDetailScreen
from station.tui.snapshot import Snapshot
from station.tui.stick_actions import (
    DEFAULT_FOLDER,
    can_export,
    export_detail,
    export_in_thread,
    stick_folder,
)
from station.tui.widgets.banner import NotifyBanner

# "station": in a shop (many stations on one queue) which one has, or last had, the job
COLUMNS = ("id", "name", "state", "station", "copies", "course", "reason")


def job_cells(j: Job) -> tuple[str, ...]:
    course = f"{j.last_course}/{j.total_courses}" if j.total_courses else "-"
    return (str(j.id), j.name, j.state.value, j.station or "-", f"{j.copies_done}/{j.copies}",
            course, j.reason)


class QueueScreen(StationScreen):
    BINDINGS = [
        Binding("enter", "open_job", "Open"),
        Binding("a", "add", "Add"),
        Binding("e", "edit", "Edit"),
        Binding("c", "cancel_job", "Cancel"),
        Binding("r", "retry", "Retry"),
        Binding("u", "move(-1)", "Up"),
        Binding("d", "move(1)", "Down"),
        Binding("p", "toggle_pause", "Queue"),
        Binding("x", "export_job", "Export to stick"),
        Binding("k", "mark_knitted", "Mark knitted"),
    ]

    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        yield Label("", id="queue-state")
        yield DataTable(id="jobs", cursor_type="row", zebra_stripes=True)
        yield Label("", id="job-reason")
        yield Label("", id="export-detail")
        with Horizontal(classes="buttons"):
            for label, wid, variant in (("Add", "add", "primary"), ("Open", "open", "default"),
                                        ("Edit", "edit", "default"), ("Up", "up", "default"),
                                        ("Down", "down", "default"),
                                        ("Cancel", "cancel", "error"),
                                        ("Retry", "retry", "default"),
                                        # short labels: ten buttons fit in 80 columns
                                        ("Export", "export", "default"),
                                        ("Knitted", "knitted", "default"),
                                        ("Pause", "pause", "default")):
                yield Button(label, id=wid, variant=variant, compact=True)
        yield station_footer()


    # -- drawing ------------------------------------------------------------------------------

    def selected(self) -> Job | None:
        table = self.query_one(DataTable)
        if table.row_count == 0:
            return None
        key = table.coordinate_to_cell_key(table.cursor_coordinate).row_key
        return self.app.snapshot.job(int(key.value))

    def show(self, snap: Snapshot) -> None:
        self._fill(snap)
        state = f"PAUSED: {snap.pause_reason}" if snap.paused else "running"
        self.query_one("#queue-state", Label).update(
            f"Queue {state} - {plural(len(snap.jobs), 'job')}")
        self.query_one("#pause", Button).label = "Resume" if snap.paused else "Pause"
        self._enable()

    def _fill(self, snap: Snapshot) -> None:
        table = self.query_one(DataTable)
        if not table.columns:  # here, not in on_mount: the first draw may come before it
            for col in COLUMNS:
                table.add_column(col, key=col)
        shown = getattr(self, "_shown", None)
        if shown is not None and [j.id for j in shown] == [j.id for j in snap.jobs]:
            before = {j.id: job_cells(j) for j in shown}
            for j in snap.jobs:  # same rows in the same order: change only the cells that moved
                cells = job_cells(j)
                for col, old, new in zip(COLUMNS, before[j.id], cells, strict=True):
                    if old != new:
                        table.update_cell(str(j.id), col, new)
            self._shown = snap.jobs
            return
        keep = self.selected()
        self._shown = snap.jobs
        table.clear()
        for j in snap.jobs:
            table.add_row(*job_cells(j), key=str(j.id))
        if keep is not None and snap.job(keep.id) is not None:
            table.move_cursor(row=table.get_row_index(str(keep.id)))

    def _enable(self) -> None:
        for action, button in (("move", "#up"), ("move", "#down"), ("cancel_job", "#cancel"),
                               ("retry", "#retry"), ("edit", "#edit"), ("open_job", "#open"),
                               ("export_job", "#export"), ("mark_knitted", "#knitted")):
            self.query_one(button, Button).disabled = not self.enabled(action, ())
        job = self.selected()
        self.query_one("#job-reason", Label).update(
            f"job {job.id} {job.name}: {job.state.value} - {job.reason}" if job else "")
        text = export_detail(self.app.queue, job)
        detail = self.query_one("#export-detail", Label)
        detail.update(text)
        detail.display = bool(text)  # a row only for a job that went to a stick
        self.update_bindings()

    @on(DataTable.RowHighlighted)
    def _highlighted(self) -> None:
        self._enable()

    def enabled(self, action: str, parameters: tuple) -> bool | None:
        job = self.selected()
        if action == "cancel_job":
            return job is not None and job.state in CANCELLABLE
        if action == "retry":
            return job is not None and job.state in RETRYABLE
        if action == "edit":
            return job is not None and job.state in JobQueue.EDITABLE
        if action == "move":
            return job is not None and job.state not in TERMINAL
        if action == "export_job":
            return can_export(job)
        if action == "mark_knitted":
            return job is not None and job.state is JobState.EXPORTED
        if action == "open_job":
            return job is not None
        return True

    # -- actions ------------------------------------------------------------------------------

    def _do(self, fn, *args, **kw) -> None:
        try:
            fn(*args, **kw)
        except KnitStationError as exc:
            self.notify(str(exc), title="Queue", severity="error", timeout=8)
        self.app.refresh_snapshot()

    @on(DataTable.RowSelected)
    @on(Button.Pressed, "#open")
    def action_open_job(self) -> None:
        job = self.selected()
        if job is not None:
            self.app.push_screen(JobDetailScreen(job.id))

    @on(Button.Pressed, "#add")
    def action_add(self) -> None:
        def added(kwargs: dict | None) -> None:
            if kwargs:
                self._do(self.app.queue.add, **kwargs)

        def picked(choice: Path | str | None) -> None:
            if isinstance(choice, str):  # a bundled garment: its mesh and plan arguments
                from station.garment_jobs import garment_plan_params, write_job_garment

                try:
                    plan = write_job_garment(choice, {}, self.app.config.data_root)
                except KnitStationError as exc:
                    self.notify(str(exc), title="Garment", severity="error", timeout=10)
                    return
                self.app.push_screen(AddJobDialog(Path(plan["mesh"]),
                                                  garment_plan_params(plan)), added)
            elif choice is not None:
                self.app.push_screen(AddJobDialog(choice), added)

        from planner.garments import GARMENTS

        self.app.push_screen(FilePickerDialog(self.app.browse_root,
                                              garments=tuple(GARMENTS)), picked)

    @on(Button.Pressed, "#edit")
    def action_edit(self) -> None:
        job = self.selected()
        if job is not None and job.state in JobQueue.EDITABLE:
            edit_job(self.app, job)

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
        if job.state is JobState.EXPORTED:  # export it again: no course to ask for
            self._do(self.app.queue.retry, job.id)
            return
        retry_job(self.app, job)

    @on(Button.Pressed, "#export")
    def action_export_job(self) -> None:
        job = self.selected()
        if not can_export(job):
            return
        folder, require_mount = stick_folder(self.app.config) or (DEFAULT_FOLDER, True)

        def answered(chosen: Path | None) -> None:
            if chosen is not None:
                self.run_worker(lambda: export_in_thread(self.app.config, job.id,
                                                         chosen, require_mount),
                                thread=True, group="stick-export", exit_on_error=False)

        self.app.push_screen(ExportDialog(job, folder, require_mount=require_mount), answered)

    def on_worker_state_changed(self, event) -> None:
        worker = event.worker
        if worker.group != "stick-export" or not worker.is_finished:
            return
        if worker.error is not None:
            self.notify(str(worker.error), title="Export to stick", severity="error", timeout=10)
        else:
            self.notify(worker.result, title="Export to stick")
        self.app.refresh_snapshot()

    @on(Button.Pressed, "#knitted")
    def action_mark_knitted(self) -> None:
        job = self.selected()
        if job is None or job.state is not JobState.EXPORTED:
            return
        from station.stick.jobs import mark_knitted

        def answered(yes: bool | None) -> None:
            if yes:
                self._do(mark_knitted, self.app.queue, job.id, "marked in the UI")

        self.app.push_screen(ConfirmDialog(f"Job {job.id} {job.name} was knitted from the stick?",
                                           yes="Mark knitted"), answered)

    @on(Button.Pressed, "#pause")
    def action_toggle_pause(self) -> None:
        self.app.action_toggle_pause()

