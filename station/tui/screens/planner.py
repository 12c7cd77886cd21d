"""Planner screen: load a mesh, see its facts and boundary loops, choose start/end loops and
parameters, run the planner with per-stage progress, preview stripes and knit graph in the
terminal, see where the PNG is, and queue the result as a job.

Planning runs in a thread worker (``app.plan_run``, the same stage function the worker uses);
its progress callbacks are marshalled to the UI with ``call_from_thread``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from textual import on, work
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import (
    Button,
    Checkbox,
    Header,
    Input,
    Label,
    Select,
    SelectionList,
    Static,
)

from planner.errors import InputError, KnitStationError
from planner.knitgraph import read_knitgraph
from planner.params import DEFAULT_TIME, PAIR_SOURCES, STRATEGIES, TIME_FUNCTIONS, PlanParams
from station.tui.mesh_info import MeshInfo, read_mesh_info
from station.tui.screens.base import StationScreen, station_footer
from station.tui.screens.dialogs import FilePickerDialog
from station.tui.snapshot import Snapshot
from station.tui.widgets.banner import NotifyBanner
from station.tui.widgets.param_fields import ParamField, positive_number
from station.tui.widgets.preview import PlanPreview, graph_view, stripes_view

PREVIEW_SIZE = (56, 14)
WIDE = 110  # columns from which the previews stand beside the form (else under it)


class StageProgress(Static):
    """One line per planner stage: a 20-cell bar, percent, seconds since the stage began."""

    DEFAULT_CSS = "StageProgress { border: round $accent; height: auto; padding: 0 1; }"

    def on_mount(self) -> None:
        self.border_title = "Stages"
        self.stages: dict[str, tuple[float | None, str, float]] = {}
        self.update("not run yet")

    def reset(self) -> None:
        self.stages = {}
        self.update("starting...")

    def report(self, stage: str, fraction: float | None, message: str) -> None:
        begun = self.stages.get(stage, (None, "", time.monotonic()))[2]
        for name, (frac, msg, t0) in list(self.stages.items()):
            if name != stage and frac is not None and frac < 1:
                self.stages[name] = (1.0, msg, t0)  # a later stage began: earlier ones ended
        self.stages[stage] = (fraction, message, begun)
        lines = []
        for name, (frac, msg, _t0) in self.stages.items():
            bar = "?" * 20 if frac is None else "#" * round(20 * frac) + "." * (20 - round(
                20 * frac))
            pct = "   " if frac is None else f"{100 * frac:3.0f}%"
            lines.append(f"{name:<12} [{bar}] {pct} {msg[:40]}")
        self.update("\n".join(lines))


class PlannerScreen(StationScreen):
    NUMBERS = (("Course height (mm)", "4", "course"), ("Wale width (mm)", "4", "wale"),
               ("Scale (mesh -> mm)", "1", "scale"))
    facts: dict | None = None
    mesh_path: Path | None = None
    _focused_once = False  # the mesh field got the focus when the screen was first shown
    DEFAULT_CSS = """
    PlannerScreen #planner-body { layout: horizontal; height: 1fr; }
    PlannerScreen #planner-left { width: 48; height: auto; }
    PlannerScreen #planner-right { width: 1fr; height: auto; }
    PlannerScreen.-narrow #planner-body { layout: vertical; }
    PlannerScreen.-narrow #planner-left { width: 100%; }
    PlannerScreen.-narrow #planner-right { width: 100%; }
    PlannerScreen PlanPreview { height: auto; }
    PlannerScreen SelectionList { height: auto; max-height: 6; }
    PlannerScreen .row { height: auto; }
    PlannerScreen .row Input { width: 1fr; }
    PlannerScreen .choice { height: auto; }
    PlannerScreen .choice > Label { width: 20; padding: 0 1 0 0; }
    PlannerScreen .choice > Select { width: 1fr; }
    PlannerScreen .loops-error { color: $error; display: none; }
    PlannerScreen .loops-error.-shown { display: block; }
    PlannerScreen #png { padding: 0 1; }
    """

    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        with VerticalScroll(id="planner-body"):
            with Vertical(id="planner-left"):
                with Horizontal(classes="row"):
                    yield Input(placeholder="mesh file", id="mesh")
                    yield Button("Browse", id="browse")
                yield Static("no mesh loaded", id="facts")
                yield Label("Start loops (knitting begins here)")
                yield SelectionList[int](id="start")
                yield Label("", id="start-error", classes="loops-error")
                yield Label("End loops (knitting ends here)")
                yield SelectionList[int](id="end")
                yield Label("", id="end-error", classes="loops-error")
                for label, value, wid in self.NUMBERS:
                    yield ParamField(label, value, field_id=wid,
                                     check=lambda text, what=label: positive_number(text, what))
                with Horizontal(classes="choice"):
                    yield Label("Strategy")
                    yield Select([(s.upper(), s) for s in STRATEGIES], value="s1",
                                 allow_blank=False, id="strategy", compact=True)
                yield Checkbox("Auto-pair singular faces (S1)", id="auto-pair", compact=True)
                with Horizontal(classes="choice"):
                    yield Label("Pair source")
                    yield Select([(s, s) for s in PAIR_SOURCES], value="s2",
                                 allow_blank=False, id="pair-source",
                                 compact=True)
                with Horizontal(classes="choice"):
                    yield Label("Time function")
                    yield Select([(t, t) for t in TIME_FUNCTIONS], value=DEFAULT_TIME,
                                 allow_blank=False, id="time", compact=True)
                yield Label("", id="choice-error", classes="loops-error")
            with Vertical(id="planner-right"):
                yield StageProgress(id="stages")
                yield PlanPreview("run the planner to see the stripes", id="stripes")
                yield PlanPreview("", id="graph")
                yield Label("", id="png")
        with Horizontal(classes="buttons"):  # outside the scroll: always on screen
            yield Button("Run planner", id="run", variant="primary", disabled=True,
                         compact=True)
            yield Button("Queue it", id="queue-it", disabled=True, compact=True)
        yield station_footer()

    def on_resize(self, event) -> None:
        self.set_class(event.size.width < WIDE, "-narrow")

    def on_screen_resume(self, event) -> None:
        super().on_screen_resume(event)
        if not self._focused_once:  # the screen expects a mesh path first: typing goes there
            self._focused_once = True
            if self.mesh_path is None:
                self.query_one("#mesh", Input).focus()

    def show(self, snap: Snapshot) -> None:
        pass  # the planner screen draws from its own planning, not from the queue

    # -- mesh ---------------------------------------------------------------------------------

    @on(Button.Pressed, "#browse")
    def _browse(self) -> None:
        def picked(path: Path | None) -> None:
            if path is not None:
                self.query_one("#mesh", Input).value = str(path)
                self.load(path)

        self.app.push_screen(FilePickerDialog(self.app.browse_root), picked)

    @on(Input.Submitted, "#mesh")
    def _typed(self, event: Input.Submitted) -> None:
        self.load(Path(event.value.strip()).expanduser())

    def load(self, path: Path) -> None:
        self.mesh_path = path
        self.query_one("#facts", Static).update(f"loading {path} ...")
        self._load(path)

    @work(thread=True, exclusive=True, group="mesh")
    def _load(self, path: Path) -> None:
        self.app.call_from_thread(self._loaded, read_mesh_info(path))

    def _loaded(self, info: MeshInfo) -> None:
        start, end = self.query_one("#start", SelectionList), self.query_one("#end",
                                                                            SelectionList)
        start.clear_options()
        end.clear_options()
        if info.error:
            self.facts = None
            self.query_one("#facts", Static).update(f"[b red]{info.error}[/]")
            self.query_one("#run", Button).disabled = True
            return
        self.facts = {"loops": list(info.loops)}
        lines = [f"{info.path.name}: {info.vertices} vertices, {info.faces} faces"]
        for lp, label in zip(info.loops, info.loop_lines(), strict=True):
            lines.append("  " + label)
            start.add_option((label, lp["id"], lp["id"] == 0))
            end.add_option((label, lp["id"], lp["id"] == 1))
        self.query_one("#facts", Static).update("\n".join(lines))
        self.query_one("#run", Button).disabled = False

    # -- planning -----------------------------------------------------------------------------

    def _loops(self, wid: str, known: set[int]) -> tuple[int, ...]:
        ids = tuple(self.query_one(f"#{wid}", SelectionList).selected)
        what = "start loops" if wid == "start" else "end loops"
        if not ids:
            raise InputError(f"{what}: choose at least one boundary loop")
        missing = [i for i in ids if i not in known]
        if missing:
            raise InputError(f"{what}: no loop {', '.join(map(str, missing))} on this mesh")
        return ids

    def _show(self, wid: str, message: str) -> None:
        label = self.query_one(f"#{wid}", Label)
        label.update(message)
        label.set_class(bool(message), "-shown")

    def params(self) -> PlanParams:
        """The parameters as typed; every bad field shows its message and the first one is
        raised (an InputError) so nothing runs on a bad value."""
        errors: list[str] = []
        for field in self.query(ParamField):
            if message := field.validate_value():
                errors.append(message)
        known = {lp["id"] for lp in (self.facts or {}).get("loops", [])}
        loops: dict[str, tuple[int, ...]] = {}
        for wid in ("start", "end"):
            try:
                loops[wid] = self._loops(wid, known)
                self._show(f"{wid}-error", "")
            except InputError as exc:
                self._show(f"{wid}-error", str(exc))
                errors.append(str(exc))
        if not errors and set(loops["start"]) & set(loops["end"]):
            both = sorted(set(loops["start"]) & set(loops["end"]))
            message = f"end loops: loop {', '.join(map(str, both))} is also a start loop"
            self._show("end-error", message)
            errors.append(message)
        strategy = self.query_one("#strategy", Select).value
        auto_pair = self.query_one("#auto-pair", Checkbox).value
        message = ("auto-pair: pairs singular faces for S1; choose strategy S1 or untick it"
                   if auto_pair and strategy != "s1" else "")
        self._show("choice-error", message)
        if message:
            errors.append(message)
        if errors:
            raise InputError(errors[0])
        num = {wid: float(self.query_one(f"#{wid}", Input).value) for _l, _v, wid in
               self.NUMBERS}
        return PlanParams(start=loops["start"], end=loops["end"], course_height=num["course"],
                          wale_width=num["wale"], scale=num["scale"], strategy=str(strategy),
                          auto_pair=bool(auto_pair),
                          pair_source=str(self.query_one("#pair-source", Select).value),
                          time=str(self.query_one("#time", Select).value))

    @on(Button.Pressed, "#run")
    def run_planner(self) -> None:
        if self.app.plan_run is None:
            self.notify("this UI was started without a planner", severity="error")
            return
        try:
            params = self.params()
        except KnitStationError as exc:
            self.notify(str(exc), title="Planner", severity="error")
            return
        out = self.app.config.data_root / "plans" / self.mesh_path.stem
        out.mkdir(parents=True, exist_ok=True)
        self.query_one(StageProgress).reset()
        self.query_one("#run", Button).disabled = True
        self._plan(self.mesh_path, params, out)

    @work(thread=True, exclusive=True, group="plan")
    def _plan(self, mesh: Path, params: PlanParams, out: Path) -> None:
        def progress(stage: str, fraction: float | None, message: str) -> None:
            self.app.call_from_thread(self.query_one(StageProgress).report, stage, fraction,
                                      message)
        try:
            outcome = self.app.plan_run(mesh, params, out, None, progress)
        except KnitStationError as exc:
            self.app.call_from_thread(self._planned, out, None, str(exc))
            return
        self.app.call_from_thread(self._planned, out, outcome, "")

    def _planned(self, out: Path, outcome, error: str) -> None:
        self.query_one("#run", Button).disabled = False
        if outcome is None:
            self.notify(error, title="Planner", severity="error", timeout=10)
            self.query_one(StageProgress).report("failed", None, error)
            return
        self.planned_params = self.params()
        self.query_one("#queue-it", Button).disabled = False
        self.show_previews(out, outcome.artefacts)

    def show_previews(self, out: Path, artefacts: dict[str, str]) -> None:
        stripes = self.query_one("#stripes", PlanPreview)
        graph = self.query_one("#graph", PlanPreview)
        w, h = PREVIEW_SIZE
        forms = artefacts.get("forms")
        if forms and (out / forms).is_file():
            with np.load(out / forms) as f:
                stripes.show_text("Stripes (course x wale bands)", stripes_view(f, w, h))
        else:
            stripes.show_message("Stripes", "no forms.npz written")
        kg = artefacts.get("knitgraph")
        if kg and (out / kg).is_file():
            graph.show_text("Knit graph", graph_view(read_knitgraph(out / kg), w, h))
        else:
            graph.show_message("Knit graph", "no knit graph written")
        png = artefacts.get("stripes_png")
        self.query_one("#png", Label).update(f"PNG: {out / png}" if png else "PNG: none")

    @on(Button.Pressed, "#queue-it")
    def queue_it(self) -> None:
        try:
            job = self.app.queue.add(self.mesh_path, params=self.planned_params)
        except KnitStationError as exc:
            self.notify(str(exc), title="Queue", severity="error")
            return
        self.notify(f"queued job {job.id} {job.name}", title="Queue")
        self.app.refresh_snapshot()
