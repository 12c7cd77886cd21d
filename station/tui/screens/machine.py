"""Machine console: simulation banner, link state and health, current job with course
progress and ETA; start/stop the embedded worker and pause/resume the queue. A stick port
(``drive://DIR``) gets the stick panel: mounted or not, free space, files of ours, read from the
stick itself once a second (no worker needed)."""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.screen import Screen
from textual.widgets import Button, Footer, Header

from station.tui.snapshot import Snapshot
from station.tui.stick_actions import configured_stick_status
from station.tui.widgets.job_progress import JobProgress
from station.tui.widgets.link_health import LinkHealth
from station.tui.widgets.machine_panel import MachinePanel, SimulationBanner
from station.tui.widgets.stick_panel import StickPanel


class MachineScreen(Screen):
    BINDINGS = [
        Binding("w", "app.start_worker", "Start worker"),
        Binding("s", "app.stop_worker", "Stop worker"),
        Binding("p", "app.toggle_pause", "Pause/Resume"),
    ]

    def compose(self) -> ComposeResult:
        yield Header()
        yield SimulationBanner(id="sim-banner")
        with Horizontal(id="machine-row"):
            yield MachinePanel(id="machine-panel")
            yield LinkHealth(id="link-health")
        yield StickPanel(id="stick-panel")
        yield JobProgress(id="job-progress")
        with Horizontal(classes="buttons"):
            yield Button("Start worker", id="start-worker", variant="success")
            yield Button("Stop worker", id="stop-worker", variant="warning")
            yield Button("Pause queue", id="toggle-pause")
        yield Footer()

    def on_mount(self) -> None:
        self.watch(self.app, "snapshot", self.show, init=True)
        self.show_stick()
        self.set_interval(1.0, self.show_stick)

    def show_stick(self) -> None:
        self.query_one(StickPanel).show(configured_stick_status(self.app.config))

    def show(self, snap: Snapshot) -> None:
        app = self.app
        simulated = snap.link.get("simulated", app.config.is_simulated)
        self.query_one(SimulationBanner).show(bool(simulated))
        self.query_one(MachinePanel).show(snap, app.config.machine_port)
        self.query_one(LinkHealth).show(snap)
        self.query_one(JobProgress).show(snap)
        self.query_one("#start-worker", Button).disabled = not app.can_start_worker()
        self.query_one("#stop-worker", Button).disabled = not app.can_stop_worker()
        toggle = self.query_one("#toggle-pause", Button)
        toggle.label = "Resume queue" if snap.paused else "Pause queue"

    @on(Button.Pressed, "#start-worker")
    def _start(self) -> None:
        self.app.action_start_worker()

    @on(Button.Pressed, "#stop-worker")
    def _stop(self) -> None:
        self.app.action_stop_worker()

    @on(Button.Pressed, "#toggle-pause")
    def _toggle(self) -> None:
        self.app.action_toggle_pause()
