"""Export to stick: which folder (the stick port's, or one the operator types) for a job."""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.widgets import Button, Input, Label

from station.jobs import Job
from station.stick.mount import mount_problem
from station.tui.screens.dialogs import Dialog


class ExportDialog(Dialog):
    """Dismisses with the stick folder (checked to exist and be mounted) or None; Enter in the
    field exports, Escape cancels (the ``Dialog`` base)."""

    def __init__(self, job: Job, folder: Path, *, require_mount: bool = True):
        super().__init__()
        self.job, self.folder, self.require_mount = job, folder, require_mount

    def title_text(self) -> str:
        return f"Export job {self.job.id} {self.job.name} to the USB stick"

    def body(self) -> ComposeResult:
        yield Label("Folder of the mounted stick:", classes="wrap")
        yield Input(str(self.folder), id="folder")

    def buttons(self) -> ComposeResult:
        yield Button("Cancel", id="cancel")
        yield Button("Export", id="export", variant="primary")

    def on_mount(self) -> None:
        self.query_one("#folder", Input).focus()

    @on(Button.Pressed, "#export")
    def submit(self) -> None:
        folder = Path(self.query_one("#folder", Input).value.strip())
        problem = mount_problem(folder, require_mount=self.require_mount)
        if problem is not None:
            self.show_error(problem)
            return
        self.dismiss(folder)
