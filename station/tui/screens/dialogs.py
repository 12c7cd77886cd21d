"""Modal dialogs: confirm an action, pick a file, describe a new job (or edit one), choose a
restart course. Each dismisses with its answer (``None`` = the operator backed out).

Every dialog is a ``Dialog``: a bordered box centred on the screen, a title, a body that
scrolls (so the buttons stay on a 24-row terminal however long the form), one error line and
the buttons. Enter in a field submits, Escape cancels. The styles are the ``Dialog`` class's
own: Textual scopes a class's ``DEFAULT_CSS`` to that class, so a rule written for
``ModalScreen`` there would match nothing.
"""

from __future__ import annotations

from pathlib import Path

from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Button, Checkbox, DirectoryTree, Input, Label, Select, Static

from planner.errors import InputError
from planner.params import PAIR_SOURCES, STRATEGIES, TIME_FUNCTIONS, PlanParams
from station.jobs import Job
from station.tui.mesh_info import MeshInfo, read_mesh_info
from station.tui.widgets.param_fields import ParamField, loop_ids, positive_number

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")


class Dialog(ModalScreen):
    """Title, scrolling body, error line, buttons; subclasses give ``body``, ``buttons`` and
    ``submit`` (Enter in a field, or the primary button)."""

    DEFAULT_CSS = """
    Dialog { align: center middle; }
    Dialog > #dialog { width: 90%; max-width: 100; height: auto; max-height: 100%;
                       border: thick $accent; background: $surface; padding: 0 1; }
    Dialog #dialog-title { text-style: bold; width: 100%; }
    Dialog #body { height: auto; max-height: 65vh; }
    Dialog .wrap { width: 100%; }
    Dialog #error { color: $error; width: 100%; }
    Dialog Horizontal.buttons { height: auto; align-horizontal: right; }
    Dialog Horizontal.buttons Button { margin-left: 2; min-width: 8; }
    Dialog DirectoryTree { height: 10; }
    Dialog .choice { height: auto; }
    Dialog .choice > Label { width: 20; padding: 0 1 0 0; }
    Dialog .choice > Select { width: 1fr; }
    """
    BINDINGS = [Binding("escape", "cancel", "Back")]
    TITLE_TEXT = ""

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Label(self.title_text(), id="dialog-title")
            with VerticalScroll(id="body"):
                yield from self.body()
            yield Label("", id="error")
            with Horizontal(classes="buttons"):
                for button in self.buttons():
                    button.compact = True  # one row each: the form keeps the rows
                    yield button

    def title_text(self) -> str:
        return self.TITLE_TEXT

    def body(self) -> ComposeResult:
        yield from ()

    def buttons(self) -> ComposeResult:
        yield from ()

    def show_error(self, message: str) -> None:
        self.query_one("#error", Label).update(message)

    def submit(self) -> None:
        """Enter in a field or the primary button; a dialog with a form overrides it."""

    @on(Input.Submitted)
    def _entered(self, event: Input.Submitted) -> None:
        event.stop()
        self.submit()

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)


class ConfirmDialog(Dialog):
    """Yes/No before an action; "No" has the focus, so a stray Enter answers No. Escape or No
    answer False."""

    BINDINGS = [Binding("escape", "no", "Back"), Binding("y", "yes", "Yes")]

    def __init__(self, question: str, yes: str = "Yes", *, danger: bool = True):
        super().__init__()
        self.question = question
        self.yes = yes
        self.danger = danger

    def title_text(self) -> str:
        return "Confirm"

    def body(self) -> ComposeResult:
        yield Label(self.question, id="question", classes="wrap")

    def buttons(self) -> ComposeResult:
        yield Button("No", id="no")
        yield Button(self.yes, id="yes", variant="error" if self.danger else "success")

    def on_mount(self) -> None:
        self.query_one("#no", Button).focus()

    @on(Button.Pressed, "#yes")
    def action_yes(self) -> None:
        self.dismiss(True)

    @on(Button.Pressed, "#no")
    def action_no(self) -> None:
        self.dismiss(False)


class FilePickerDialog(Dialog):
    """A directory tree filtered to meshes, plus a path field for typing; with ``garments``, a
    choice of bundled garments too. Dismisses with the file's path, or a garment's name (str)."""

    def __init__(self, start: Path, suffixes: tuple[str, ...] = MESH_SUFFIXES, *,
                 garments: tuple[str, ...] = ()):
        super().__init__()
        self.start = Path(start)
        self.suffixes = suffixes
        self.garments = garments

    def title_text(self) -> str:
        return f"Choose a mesh ({', '.join(self.suffixes)})"

    def body(self) -> ComposeResult:
        tree = DirectoryTree(self.start, id="tree")
        tree.filter_paths = lambda paths: [  # type: ignore[method-assign]
            p for p in paths if not p.name.startswith(".") and
            (p.is_dir() or p.suffix.lower() in self.suffixes)]
        yield tree
        yield Input(placeholder="or type a path", id="path")
        if self.garments:
            with Horizontal(classes="choice"):
                yield Label("or a garment")
                yield Select([(g, g) for g in self.garments], prompt="(a mesh file)",
                             id="garment", compact=True)

    def buttons(self) -> ComposeResult:
        yield Button("Cancel", id="cancel")
        yield Button("Choose", id="choose", variant="primary")

    def on_mount(self) -> None:
        self.query_one("#path", Input).focus()

    @on(DirectoryTree.FileSelected)
    def picked(self, event: DirectoryTree.FileSelected) -> None:
        self.query_one("#path", Input).value = str(event.path)

    @on(Button.Pressed, "#choose")
    def submit(self) -> None:
        if self.garments:
            garment = self.query_one("#garment", Select).value
            if isinstance(garment, str):  # a garment: its mesh is made in the data root
                self.dismiss(garment)
                return
        text = self.query_one("#path", Input).value.strip()
        path = Path(text).expanduser()
        if not text or not path.is_file():
            self.show_error(f"{text or '(empty)'}: no such file; type a path or pick one "
                            "in the tree")
            return
        self.dismiss(path)


class AddJobDialog(Dialog):
    """Mesh, name, copies and plan parameters of a new job (or of ``job``, to edit it).

    The mesh is read first (off the UI thread): its loops and tips are listed, and loop ids
    and vertex indices are checked against it beside their fields, so a job that cannot be
    planned is never queued. Dismisses with ``queue.add`` keywords (mesh, name, params,
    copies)."""

    def __init__(self, mesh: Path, defaults: PlanParams | None = None, *,
                 job: Job | None = None):
        super().__init__()
        self.mesh = mesh
        self.job = job
        self.defaults = defaults or (job.params if job else PlanParams(start=(0,), end=(1,)))
        self.info: MeshInfo | None = None

    def title_text(self) -> str:
        if self.job is not None:
            return f"Edit job {self.job.id} {self.job.name} ({self.job.state.value}): it is " \
                   "planned again"
        return f"Add a job for {self.mesh}"

    def body(self) -> ComposeResult:
        d = self.defaults
        yield Static(f"reading {self.mesh} ...", id="mesh-facts", classes="wrap")
        if self.job is None:
            yield ParamField("Job name", self.mesh.stem, field_id="name", check=lambda t: None)
        yield ParamField("Start loops", ",".join(map(str, d.start)), field_id="start",
                         check=self._start_ids, placeholder="loop ids, e.g. 0 or 0,2")
        yield ParamField("End loops", ",".join(map(str, d.end)), field_id="end",
                         check=self._end_ids, placeholder="loop ids, e.g. 1")
        yield ParamField("End vertices", self._vertex_text(d), field_id="end-vertex",
                         check=self._vertices,
                         placeholder="instead of end loops: 12, or 12,40, or tips")
        yield ParamField("Course height (mm)", f"{d.course_height:g}", field_id="course",
                         check=lambda t: positive_number(t, "Course height (mm)"))
        yield ParamField("Wale width (mm)", f"{d.wale_width:g}", field_id="wale",
                         check=lambda t: positive_number(t, "Wale width (mm)"))
        if self.job is None:
            yield ParamField("Copies", "1", field_id="copies", check=self._count)
        with Horizontal(classes="choice"):
            yield Label("Strategy")
            yield Select([(s.upper(), s) for s in STRATEGIES], value=d.strategy,
                         allow_blank=False, id="strategy", compact=True)
        yield Checkbox("Auto-pair singular faces (S1)", d.auto_pair, id="auto-pair",
                       compact=True)
        with Horizontal(classes="choice"):
            yield Label("Pair source")
            yield Select([(s, s) for s in PAIR_SOURCES], value=d.pair_source,
                         allow_blank=False, id="pair-source", compact=True)
        with Horizontal(classes="choice"):
            yield Label("Time function")
            yield Select([(t, t) for t in TIME_FUNCTIONS], value=d.time, allow_blank=False,
                         id="time", compact=True)

    def buttons(self) -> ComposeResult:
        yield Button("Cancel", id="cancel")
        yield Button("Save" if self.job else "Add", id="add", variant="primary",
                     disabled=True)

    def on_mount(self) -> None:
        self.query_one("#start", Input).focus()
        self._read(self.mesh, self.defaults.scale)

    @work(thread=True, exclusive=True, group="mesh-info")
    def _read(self, path: Path, scale: float) -> None:
        info = read_mesh_info(path, scale)
        self.app.call_from_thread(self._mesh_read, info)

    def _mesh_read(self, info: MeshInfo) -> None:
        self.info = info
        facts = self.query_one("#mesh-facts", Static)
        if info.error:
            facts.update(f"[b red]cannot read the mesh: {info.error}[/]")
            self.show_error("choose another mesh: this one cannot be planned")
            return
        lines = [f"{info.path.name}: {info.vertices} vertices, {info.faces} faces, "
                 f"{len(info.loops)} boundary loop(s)"] + ["  " + t for t in info.loop_lines()]
        if info.tips:
            lines.append(f"  tips from loop 0: {', '.join(map(str, info.tips))} "
                         "(End vertices: tips)")
        facts.update("\n".join(lines))
        for f in self.query(ParamField):
            f.validate_value()
        self.query_one("#add", Button).disabled = False

    # -- checks (each raises InputError with the text shown beside its field) -----------------

    def _known(self) -> tuple[int, ...] | None:
        return self.info.loop_ids if self.info and not self.info.error else None

    def _start_ids(self, text: str) -> tuple[int, ...]:
        return loop_ids(text, "start loops", self._known())

    def _end_ids(self, text: str) -> tuple[int, ...]:
        return loop_ids(text, "end loops", self._known(), allow_empty=True)

    @staticmethod
    def _count(text: str) -> None:
        if not text.isdigit() or int(text) < 1:
            raise InputError(f"copies: {text or '(empty)'!r} must be a whole number, 1 or more")

    @staticmethod
    def _vertex_text(d: PlanParams) -> str:
        if d.end_tips:
            return "tips"
        vs = d.end_vertices or (() if d.end_vertex is None else (d.end_vertex,))
        return ",".join(map(str, vs))

    def _vertices(self, text: str) -> dict:
        """PlanParams keywords for the field: ``12``, ``12,40`` or ``tips`` (every protrusion
        tip, ``planner.ends``); empty for end loops. Indices must exist on the mesh."""
        t = text.strip().lower()
        if t == "tips":
            return {"end_tips": True}
        parts = [p.strip() for p in t.split(",") if p.strip()]
        if not all(p.isdigit() for p in parts):
            raise InputError(f"end vertices: {text!r} must be vertex indices (e.g. 12 or "
                             "12,40) or 'tips'")
        vs = tuple(int(p) for p in parts)
        if self.info is not None and not self.info.error:
            bad = [v for v in vs if v >= self.info.vertices]
            if bad:
                raise InputError(f"end vertices: no vertex {', '.join(map(str, bad))} on this "
                                 f"mesh (vertices 0..{self.info.vertices - 1})")
        return {"end_vertex": vs[0] if len(vs) == 1 else None,
                "end_vertices": vs if len(vs) > 1 else ()}

    def _value(self, wid: str) -> str:
        return self.query_one(f"#{wid}", Input).value.strip()

    @on(Button.Pressed, "#add")
    def submit(self) -> None:
        if self.info is None or self.info.error:
            self.show_error("the mesh is not read yet" if self.info is None else
                            f"cannot read the mesh: {self.info.error}")
            return
        problems = [m for f in self.query(ParamField) if (m := f.validate_value())]
        try:
            if problems:
                raise InputError(problems[0])
            vertex = self._value("end-vertex")
            start = self._start_ids(self._value("start"))
            end = () if vertex else self._end_ids(self._value("end"))
            both = sorted(set(start) & set(end))
            if both:
                raise InputError(f"end loops: loop {', '.join(map(str, both))} is also a start "
                                 "loop")
            if not vertex and not end:
                raise InputError("end: give end loops or end vertices (or 'tips')")
            params = PlanParams(start=start, end=end, **self._vertices(vertex),
                                course_height=float(self._value("course")),
                                wale_width=float(self._value("wale")),
                                scale=self.defaults.scale,
                                constraints=self.defaults.constraints,
                                strategy=str(self.query_one("#strategy", Select).value),
                                auto_pair=self.query_one("#auto-pair", Checkbox).value,
                                pair_source=str(self.query_one("#pair-source", Select).value),
                                time=str(self.query_one("#time", Select).value))
            copies = int(self._value("copies")) if self.job is None else self.job.copies
        except InputError as exc:
            self.show_error(str(exc))
            return
        name = self._value("name") or None if self.job is None else self.job.name
        self.dismiss({"mesh": self.mesh, "name": name, "params": params, "copies": copies})


class RetryDialog(Dialog):
    """Restart course for a failed / interrupted job (0 = from the start)."""

    def __init__(self, job: Job):
        super().__init__()
        self.job = job

    def title_text(self) -> str:
        return f"Retry job {self.job.id} {self.job.name}"

    def body(self) -> ComposeResult:
        j = self.job
        yield Label(f"{j.state.value}: {j.reason}", classes="wrap")
        yield Label(f"Restart knitting at course (0 = from the start; the machine stopped at "
                    f"{j.last_course} of {j.total_courses or '?'}):", classes="wrap")
        yield Input(str(j.last_course if j.artefacts.get("dat") else 0), id="course")

    def buttons(self) -> ComposeResult:
        yield Button("Cancel", id="cancel")
        yield Button("Retry", id="retry", variant="primary")

    def on_mount(self) -> None:
        self.query_one("#course", Input).focus()

    @on(Button.Pressed, "#retry")
    def submit(self) -> None:
        text = self.query_one("#course", Input).value.strip()
        if not text.isdigit():
            self.show_error(f"{text!r}: give a course number, 0 or more")
            return
        self.dismiss(int(text))
