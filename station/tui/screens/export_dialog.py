"""Export to stick: which folder (the stick port's, or one the operator types) for a job."""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label

from station.jobs import Job
from station.stick.mount import mount_problem
from station.tui.screens.dialogs import DIALOG_CSS


class ExportDialog(ModalScreen[Path | None]):
    """Dismisses with the stick folder (checked to exist and be mounted) or None."""

    DEFAULT_CSS = DIALOG_CSS
    BINDINGS = [Binding("escape", "cancel", "Back")]

    def __init__(self, job: Job, folder: Path, *, require_mount: bool = True):
        super().__init__()
        self.job, self.folder, self.require_mount = job, folder, require_mount

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(f"Export job {self.job.id} {self.job.name} to the USB stick at:")
            yield Input(str(self.folder), id="folder")
            yield Label("", id="error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Cancel", id="cancel")
                yield Button("Export", id="export", variant="primary")

    @on(Input.Submitted)
    @on(Button.Pressed, "#export")
    def export(self) -> None:
        folder = Path(self.query_one("#folder", Input).value.strip())
        problem = mount_problem(folder, require_mount=self.require_mount)
        if problem is not None:
            self.query_one("#error", Label).update(problem)
            return
        self.dismiss(folder)

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)
