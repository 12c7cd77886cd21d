"""Modal dialogs: confirm a destructive action, pick a file, describe a new job, choose a
restart course. Each dismisses with its answer (``None`` = the operator backed out)."""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Checkbox, DirectoryTree, Input, Label, Select

from planner.errors import InputError
from planner.params import PAIR_SOURCES, STRATEGIES, PlanParams
from station.jobs import Job
from station.tui.widgets.param_fields import ParamField, loop_ids, positive_number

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
ModalScreen .choice { height: auto; }
ModalScreen .choice > Label { width: 20; padding: 0 1 0 0; }
ModalScreen .choice > Select { width: 1fr; }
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

        def ids(what: str, empty: bool = False):
            return lambda text: loop_ids(text, what, allow_empty=empty)

        def count(text: str) -> None:
            if not text.isdigit() or int(text) < 1:
                raise InputError(f"copies: {text or '(empty)'!r} must be a whole number, 1 or more")

        with Vertical():
            yield Label(f"Add a job for {self.mesh}")
            yield ParamField("Job name", self.mesh.stem, field_id="name", check=lambda t: None)
            yield ParamField("Start loops", ",".join(map(str, d.start)), field_id="start",
                             check=ids("start loops"), placeholder="loop ids, e.g. 0 or 0,2")
            yield ParamField("End loops", ",".join(map(str, d.end)), field_id="end",
                             check=ids("end loops", True), placeholder="loop ids, e.g. 1")
            yield ParamField("End vertices", self._vertex_text(d), field_id="end-vertex",
                             check=self._vertices,
                             placeholder="instead of end loops: 12, or 12,40, or tips")
            yield ParamField("Course height (mm)", f"{d.course_height:g}", field_id="course",
                             check=lambda t: positive_number(t, "Course height (mm)"))
            yield ParamField("Wale width (mm)", f"{d.wale_width:g}", field_id="wale",
                             check=lambda t: positive_number(t, "Wale width (mm)"))
            yield ParamField("Copies", "1", field_id="copies", check=count)
            with Horizontal(classes="choice"):
                yield Label("Strategy")
                yield Select([(s.upper(), s) for s in STRATEGIES], value=d.strategy,
                             allow_blank=False, id="strategy", compact=True)
            yield Checkbox("Auto-pair singular faces (S1)", d.auto_pair, id="auto-pair",
                           compact=True)
            with Horizontal(classes="choice"):
                yield Label("Pair source")
                yield Select([(s, s) for s in PAIR_SOURCES], value=d.pair_source,
                             allow_blank=False, id="pair-source",
                                 compact=True)
            yield Label("", id="error", classes="error")
            with Horizontal(classes="buttons"):
                yield Button("Cancel", id="cancel")
                yield Button("Add", id="add", variant="primary")

    @staticmethod
    def _vertex_text(d: PlanParams) -> str:
        if d.end_tips:
            return "tips"
        vs = d.end_vertices or (() if d.end_vertex is None else (d.end_vertex,))
        return ",".join(map(str, vs))

    @staticmethod
    def _vertices(text: str) -> dict:
        """PlanParams keywords for the field: ``12``, ``12,40`` or ``tips`` (every protrusion
        tip, ``planner.ends``); empty for end loops."""
        t = text.strip().lower()
        if t == "tips":
            return {"end_tips": True}
        parts = [p.strip() for p in t.split(",") if p.strip()]
        if not all(p.isdigit() for p in parts):
            raise InputError(f"end vertices: {text!r} must be vertex indices (e.g. 12 or "
                             "12,40) or 'tips'")
        vs = tuple(int(p) for p in parts)
        return {"end_vertex": vs[0] if len(vs) == 1 else None,
                "end_vertices": vs if len(vs) > 1 else ()}

    def _value(self, wid: str) -> str:
        return self.query_one(f"#{wid}", Input).value.strip()

    @on(Button.Pressed, "#add")
    def add(self) -> None:
        problems = [m for f in self.query(ParamField) if (m := f.validate_value())]
        try:
            if problems:
                raise InputError(problems[0])
            vertex = self._value("end-vertex")
            params = PlanParams(start=loop_ids(self._value("start"), "start loops"),
                                end=() if vertex else loop_ids(self._value("end"), "end loops",
                                                               allow_empty=True),
                                **self._vertices(vertex),
                                course_height=float(self._value("course")),
                                wale_width=float(self._value("wale")),
                                strategy=str(self.query_one("#strategy", Select).value),
                                auto_pair=self.query_one("#auto-pair", Checkbox).value,
                                pair_source=str(self.query_one("#pair-source", Select).value))
            copies = int(self._value("copies"))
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
