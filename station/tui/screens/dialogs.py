"""Modal dialogs: confirm a destructive action, pick a file, describe a new job, choose a
restart course. Each dismisses with its answer (``None`` = the operator backed out)."""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, DirectoryTree, Input, Label

from planner.errors import InputError
from planner.pipeline import PlanParams
from station.jobs import Job

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")

DIALOG_CSS = """
ModalScreen { align: center middle; }
ModalScreen > Vertical { width: 80%; max-width: 100; height: auto; max-height: 90%;
                         border: thick $accent; background: $surface; padding: 1 2; }
ModalScreen Horizontal.buttons { height: auto; align-horizontal: right; margin-top: 1; }
ModalScreen Horizontal.buttons Button { margin-left: 2; }
ModalScreen .error { color: $error; }
ModalScreen Input { margin-bottom: 1; }
ModalScreen DirectoryTree { height: 14; }
"""


class ConfirmDialog(ModalScreen[bool]):
    """Yes/No for a destructive action; Escape or No answers False."""

    DEFAULT_CSS = DIALOG_CSS
    BINDINGS = [Binding("escape", "no", "Back"), Binding("y", "yes", "Yes")]

    def __init__(self, question: str, yes: str = "Yes"):
        super().__init__()
        self.question = question
        self.yes = yes

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(self.question, id="question")
            with Horizontal(classes="buttons"):
                yield Button("No", id="no")
                yield Button(self.yes, id="yes", variant="error")

    def on_mount(self) -> None:
        self.query_one("#no", Button).focus()

    @on(Button.Pressed, "#yes")
    def action_yes(self) -> None:
        self.dismiss(True)

    @on(Button.Pressed, "#no")
    def action_no(self) -> None:
        self.dismiss(False)


class FilePickerDialog(ModalScreen[Path | None]):
    """A directory tree filtered to meshes, plus a path field for typing."""

    DEFAULT_CSS = DIALOG_CSS
    BINDINGS = [Binding("escape", "cancel", "Back")]

    def __init__(self, start: Path, suffixes: tuple[str, ...] = MESH_SUFFIXES):
        super().__init__()
        self.start = Path(start)
        self.suffixes = suffixes

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(f"Choose a mesh ({', '.join(self.suffixes)})")
            tree = DirectoryTree(self.start, id="tree")
            tree.filter_paths = lambda paths: [  # type: ignore[method-assign]
                p for p in paths if not p.name.startswith(".") and
                (p.is_dir() or p.suffix.lower() in self.suffixes)]
            yield tree
            yield Input(placeholder="or type a path", id="path")
            yield Label("", id="error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Cancel", id="cancel")
                yield Button("Choose", id="choose", variant="primary")

    @on(DirectoryTree.FileSelected)
    def picked(self, event: DirectoryTree.FileSelected) -> None:
        self.query_one("#path", Input).value = str(event.path)

    @on(Input.Submitted, "#path")
    @on(Button.Pressed, "#choose")
    def choose(self) -> None:
        text = self.query_one("#path", Input).value.strip()
        path = Path(text).expanduser()
        if not text or not path.is_file():
            self.query_one("#error", Label).update(f"{text or '(empty)'}: no such file")
            return
        self.dismiss(path)

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)


def parse_ids(text: str, what: str) -> tuple[int, ...]:
    try:
        return tuple(int(t) for t in text.replace(" ", "").split(",") if t)
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a list of loop ids like 0 or 0,2") from None


def _number(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{what}: {text!r} is not a number") from None


class AddJobDialog(ModalScreen[dict | None]):
    """Mesh, name, copies and plan parameters of a new job; dismisses with ``queue.add`` kwargs."""

    DEFAULT_CSS = DIALOG_CSS
    BINDINGS = [Binding("escape", "cancel", "Back")]

    def __init__(self, mesh: Path, defaults: PlanParams | None = None):
        super().__init__()
        self.mesh = mesh
        self.defaults = defaults or PlanParams(start=(0,), end=(1,))

    def compose(self) -> ComposeResult:
        d = self.defaults
        with Vertical():
            yield Label(f"Add a job for {self.mesh}")
            yield Input(self.mesh.stem, placeholder="job name", id="name")
            yield Input(",".join(map(str, d.start)), placeholder="start loop ids", id="start")
            yield Input(",".join(map(str, d.end)), placeholder="end loop ids", id="end")
            yield Input("" if d.end_vertex is None else str(d.end_vertex),
                        placeholder="or end vertex (a cap with one opening)", id="end-vertex")
            yield Input(f"{d.course_height:g}", placeholder="course height mm", id="course")
            yield Input(f"{d.wale_width:g}", placeholder="wale width mm", id="wale")
            yield Input("1", placeholder="copies", id="copies")
            yield Label("", id="error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Cancel", id="cancel")
                yield Button("Add", id="add", variant="primary")

    def _value(self, wid: str) -> str:
        return self.query_one(f"#{wid}", Input).value.strip()

    @on(Button.Pressed, "#add")
    def add(self) -> None:
        try:
            vertex = self._value("end-vertex")
            params = PlanParams(start=parse_ids(self._value("start"), "start"),
                                end=() if vertex else parse_ids(self._value("end"), "end"),
                                end_vertex=int(_number(vertex, "end vertex")) if vertex else None,
                                course_height=_number(self._value("course"), "course height"),
                                wale_width=_number(self._value("wale"), "wale width"))
            copies = int(_number(self._value("copies"), "copies"))
        except InputError as exc:
            self.query_one("#error", Label).update(str(exc))
            return
        self.dismiss({"mesh": self.mesh, "name": self._value("name") or None, "params": params,
                      "copies": copies})

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)


class RetryDialog(ModalScreen[int | None]):
    """Restart course for a failed / interrupted job (0 = from the start)."""

    DEFAULT_CSS = DIALOG_CSS
    BINDINGS = [Binding("escape", "cancel", "Back")]

    def __init__(self, job: Job):
        super().__init__()
        self.job = job

    def compose(self) -> ComposeResult:
        j = self.job
        with Vertical():
            yield Label(f"Retry job {j.id} {j.name} ({j.state.value}: {j.reason})")
            yield Label(f"Restart knitting at course (0 = from the start; the machine "
                        f"stopped at {j.last_course} of {j.total_courses or '?'}):")
            yield Input(str(j.last_course if j.artefacts.get("dat") else 0), id="course")
            yield Label("", id="error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Cancel", id="cancel")
                yield Button("Retry", id="retry", variant="primary")

    @on(Input.Submitted)
    @on(Button.Pressed, "#retry")
    def retry(self) -> None:
        text = self.query_one("#course", Input).value.strip()
        if not text.isdigit():
            self.query_one("#error", Label).update(f"{text!r}: give a course number, 0 or more")
            return
        self.dismiss(int(text))

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)
