"""One job in full (Enter on a queue row): state and the whole reason, its parameters, its
history, the report's figures, and the stripes and knit-graph previews of its plan (the row of
the current course highlighted while it knits). Edit (queued or ended jobs) and retry from
here; Escape goes back to the queue.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, VerticalScroll
from textual.widgets import Button, Header, Static

from planner.errors import KnitStationError
from planner.knitgraph import read_knitgraph
from planner.mesh.load import load_mesh
from planner.params import PlanParams
from station.jobs import Job
from station.jobs.state import RETRYABLE
from station.queue import JobQueue
from station.tui.report_lines import report_lines
from station.tui.screens.base import StationScreen, station_footer
from station.tui.screens.job_actions import edit_job, retry_job
from station.tui.snapshot import Snapshot
from station.tui.widgets.banner import NotifyBanner
from station.tui.widgets.preview import PlanPreview, graph_view, mesh_view, stripes_view

PREVIEW_SIZE = (60, 14)


def params_lines(p: PlanParams) -> list[str]:
    """The parameters an operator set (defaults left out except the main ones)."""
    default = PlanParams(start=p.start)
    keep = {"start", "end", "course_height", "wale_width", "strategy"}
    out = []
    for key, value in asdict(p).items():
        if key in keep or value != getattr(default, key):
            if isinstance(value, tuple | list):
                value = ",".join(map(str, value)) or "-"
            out.append(f"{key:<14} {value}")
    return out


def figures_lines(job: Job, folder: Path) -> list[str]:
    """The job's figures (worker stats) and what the plan report says of the fabric
    (``station.tui.report_lines``)."""
    out = [f"{k:<14} {v:.2f}" if isinstance(v, float) else f"{k:<14} {v}"
           for k, v in sorted(job.stats.items())]
    report = folder / job.artefacts.get("report", "report.json")
    if report.is_file():
        try:
            data = json.loads(report.read_text())
        except (OSError, ValueError):
            data = {}
        out += report_lines(data if isinstance(data, dict) else {})
    return out or ["no figures yet (the job is not planned)"]


class JobDetailScreen(StationScreen):
    BINDINGS = [
        Binding("escape", "close", "Back"),
        Binding("e", "edit", "Edit"),
        Binding("r", "retry", "Retry"),
    ]
    DEFAULT_CSS = """
    JobDetailScreen #detail { height: 1fr; }
    JobDetailScreen .section { border: round $accent; height: auto; padding: 0 1; }
    JobDetailScreen PlanPreview { height: auto; }
    """

    def __init__(self, job_id: int):
        super().__init__()
        self.job_id = job_id
        self._graph = None  # the knit graph, read once
        self._forms_shown = False
        self._mesh_shown = False
        self._graph_drawn: int | None | bool = False  # highlighted row last drawn

    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        with VerticalScroll(id="detail"):
            yield Static("", id="summary", classes="section")
            yield Static("", id="params", classes="section")
            yield Static("", id="figures", classes="section")
            yield Static("", id="history", classes="section")
            yield PlanPreview("not planned yet", id="stripes")
            yield PlanPreview("not planned yet", id="graph")
        with Horizontal(classes="buttons"):
            yield Button("Back", id="close", compact=True)
            yield Button("Edit", id="edit", compact=True)
            yield Button("Retry", id="retry", compact=True)
        yield station_footer()

    def on_mount(self) -> None:  # (Textual runs StationScreen.on_mount too)
        for wid, title in (("summary", "Job"), ("params", "Parameters"),
                           ("figures", "Figures"), ("history", "History")):
            self.query_one(f"#{wid}").border_title = title
        self._draw(self.app.snapshot)

    @property
    def job(self) -> Job | None:
        return self.app.snapshot.job(self.job_id)

    def show(self, snap: Snapshot) -> None:
        job = snap.job(self.job_id)
        if job is None:
            self.query_one("#summary", Static).update(f"job {self.job_id}: no longer queued")
            return
        folder = self.app.queue.folder(job)
        course = f"course {job.last_course} of {job.total_courses}" if job.total_courses \
            else "not planned yet"
        self.query_one("#summary", Static).update(
            f"job {job.id} {job.name}: {job.state.value}, copy {job.copies_done} of "
            f"{job.copies} done, {course}\n{job.reason}\nmesh {folder / job.mesh}")
        self.query_one("#params", Static).update("\n".join(params_lines(job.params)))
        self.query_one("#figures", Static).update("\n".join(figures_lines(job, folder)))
        history = self.app.queue.history(job.id)
        self.query_one("#history", Static).update("\n".join(
            f"{time.strftime('%H:%M:%S', time.localtime(h.at))} "
            f"{(h.old.value if h.old else '-')} -> {h.new.value}: {h.reason}"
            for h in history[-12:]))
        self._previews(job, folder, snap)
        for b, ok in (("#edit", job.state in JobQueue.EDITABLE), ("#retry",
                                                                   job.state in RETRYABLE)):
            self.query_one(b, Button).disabled = not ok

    def _previews(self, job: Job, folder: Path, snap: Snapshot) -> None:
        w, h = PREVIEW_SIZE
        forms = folder / job.artefacts.get("forms", "forms.npz")
        if not self._forms_shown and forms.is_file():
            with np.load(forms) as f:
                self.query_one("#stripes", PlanPreview).show_text("Stripes", stripes_view(
                    f, w, h))
            self._forms_shown = True
        elif not self._forms_shown and not self._mesh_shown:  # queued: the mesh itself
            self._mesh_shown = True
            try:
                mesh = load_mesh(folder / job.mesh, scale=job.params.scale)
            except KnitStationError as exc:
                self.query_one("#stripes", PlanPreview).show_message("Mesh", str(exc))
            else:
                self.query_one("#stripes", PlanPreview).show_text("Mesh", mesh_view(
                    mesh, job.params.start, job.params.end, w, h))
        kg = folder / job.artefacts.get("knitgraph", "knitgraph.txt")
        if self._graph is None and kg.is_file():
            try:
                self._graph = read_knitgraph(kg)
                self._graph_drawn = False
            except KnitStationError as exc:
                self.query_one("#graph", PlanPreview).show_message("Knit graph", str(exc))
        if self._graph is not None:
            fraction = None
            st = snap.status
            if job.state.value == "knitting" and st.get("courses"):
                fraction = st.get("course", 0) / st["courses"]
            rows = len(self._graph.rows())
            key = None if fraction is None else int(fraction * rows)
            if key != self._graph_drawn:  # drawn again only when the highlighted row moves
                self._graph_drawn = key
                self.query_one("#graph", PlanPreview).show_text(
                    "Knit graph", graph_view(self._graph, w, h, fraction))

    def enabled(self, action: str, parameters: tuple) -> bool | None:
        job = self.job
        if action == "edit":
            return job is not None and job.state in JobQueue.EDITABLE
        if action == "retry":
            return job is not None and job.state in RETRYABLE
        return True

    @on(Button.Pressed, "#close")
    def action_close(self) -> None:
        self.app.pop_screen()

    @on(Button.Pressed, "#edit")
    def action_edit(self) -> None:
        job = self.job
        if job is not None and job.state in JobQueue.EDITABLE:
            self._graph, self._forms_shown = None, False  # it is planned again
            self._graph_drawn = False
            edit_job(self.app, job)

    @on(Button.Pressed, "#retry")
    def action_retry(self) -> None:
        job = self.job
        if job is not None and job.state in RETRYABLE:
            retry_job(self.app, job)
