"""Machine console: simulation banner, link state and health, current job with course
progress and ETA; start/stop the embedded worker, pause/resume the queue, and pause, resume or
abort the job on the machine. A stick port (``drive://DIR``) gets the stick panel: mounted or
not, free space, files of ours, read from the stick itself once a second while the screen is
shown (no worker needed).

Keys are offered only when they can act: machine pause while it knits, resume while it is
paused, abort while a job is on it. Starting the worker (``w``) and aborting (``x``) ask first;
the buttons take no focus, so a stray Enter presses nothing.
"""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Button, Header

from station.tui.screens.base import StationScreen, station_footer
from station.tui.screens.dialogs import ConfirmDialog
from station.tui.snapshot import Snapshot
from station.tui.stick_actions import configured_stick_status
from station.tui.widgets.banner import NotifyBanner
from station.tui.widgets.job_progress import JobProgress
from station.tui.widgets.link_health import LinkHealth
from station.tui.widgets.machine_panel import MachinePanel, SimulationBanner
from station.tui.widgets.stick_panel import StickPanel

KNITTING, PAUSED = "knitting", "paused"


def machine_state(snap: Snapshot) -> str:
    """The machine's state as the worker last saw it ("" without a worker or a link)."""
    return str(snap.link.get("state", "")) if snap.worker_pid is not None else ""


class MachineScreen(StationScreen):
    BINDINGS = [
        Binding("w", "start_worker", "Start"),
        Binding("s", "stop_worker", "Stop"),
        Binding("p", "toggle_pause", "Queue"),
        Binding("m", "pause_machine", "Pause"),
        Binding("m", "resume_machine", "Resume"),
        Binding("x", "abort_job", "Abort"),
    ]

    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        yield SimulationBanner(id="sim-banner")
        with Horizontal(id="machine-row"):
            yield MachinePanel(id="machine-panel")
            yield LinkHealth(id="link-health")
        yield StickPanel(id="stick-panel")
        yield JobProgress(id="job-progress")
        with Horizontal(classes="buttons"):
            for label, wid, variant in (("Start worker", "start-worker", "success"),
                                        ("Stop worker", "stop-worker", "warning"),
                                        ("Pause queue", "toggle-pause", "default"),
                                        ("Pause machine", "machine-pause", "warning"),
                                        ("Abort job", "abort-job", "error")):
                button = Button(label, id=wid, variant=variant, compact=True)
                button.can_focus = False  # a stray Enter must not start or stop anything
                yield button
        yield station_footer()

    def on_mount(self) -> None:
        super().on_mount()
        self.show_stick()
        self.set_interval(1.0, lambda: self.show_stick() if self.is_current else None)

    def show_stick(self) -> None:
        self.query_one(StickPanel).show(configured_stick_status(self.app.config))

    def show(self, snap: Snapshot) -> None:
        app = self.app
        simulated = snap.link.get("simulated", app.config.is_simulated)
        self.query_one(SimulationBanner).show(bool(simulated))
        self.query_one(MachinePanel).show(snap, app.config.machine_port, app.worker_error)
        self.query_one(LinkHealth).show(snap)
        self.query_one(JobProgress).show(snap)
        self.query_one("#start-worker", Button).disabled = not app.can_start_worker()
        self.query_one("#stop-worker", Button).disabled = not app.can_stop_worker()
        self.query_one("#toggle-pause", Button).label = \
            "Resume queue" if snap.paused else "Pause queue"
        state = machine_state(snap)
        pause = self.query_one("#machine-pause", Button)
        pause.label = "Resume machine" if state == PAUSED else "Pause machine"
        pause.disabled = state not in (KNITTING, PAUSED)
        self.query_one("#abort-job", Button).disabled = state not in (KNITTING, PAUSED)

    def enabled(self, action: str, parameters: tuple) -> bool | None:
        app, snap = self.app, self.app.snapshot
        state = machine_state(snap)
        if action == "start_worker":  # hidden when it cannot act: 80 columns are few
            return app.can_start_worker()
        if action == "stop_worker":
            return app.can_stop_worker()
        if action == "pause_machine":
            return state == KNITTING
        if action == "resume_machine":
            return state == PAUSED
        if action == "abort_job":
            return state in (KNITTING, PAUSED)
        return True

    # -- actions ------------------------------------------------------------------------------

    def action_start_worker(self) -> None:
        self.app.confirm_start_worker()

    def action_stop_worker(self) -> None:
        snap = self.app.snapshot
        job = snap.current_job
        if job is None or job.state.value != KNITTING or \
                machine_state(snap) not in (KNITTING, PAUSED):
            self.app.action_stop_worker()  # nothing on the machine to interrupt
            return
        self.app.push_screen(ConfirmDialog(
            f"Stop the worker? Job {job.id} {job.name} is on the machine: knitting stops "
            f"at course {snap.status.get('course', job.last_course)} and the job is "
            "interrupted (retry it from that course).", yes="Stop worker"),
            lambda yes: self.app.action_stop_worker() if yes else None)

    def action_toggle_pause(self) -> None:
        self.app.action_toggle_pause()

    def action_pause_machine(self) -> None:
        self.app.request_machine("pause", "paused from the machine screen")

    def action_resume_machine(self) -> None:
        self.app.request_machine("resume", "resumed from the machine screen")

    def action_abort_job(self) -> None:
        snap = self.app.snapshot
        job = snap.current_job
        name = f"job {job.id} {job.name}" if job else "the job"
        course = snap.status.get("course", "?")
        self.app.push_screen(ConfirmDialog(
            f"Abort {name} at course {course}? The machine stops, the job is interrupted "
            "and the queue pauses; the work knitted so far stays on the machine to take off "
            "or to finish with a retry from that course.", yes="Abort job"),
            lambda yes: self.app.request_machine("abort", "aborted from the machine screen")
            if yes else None)

    @on(Button.Pressed, "#start-worker")
    def _start(self) -> None:
        self.app.action_start_worker()  # the button is the deliberate action

    @on(Button.Pressed, "#stop-worker")
    def _stop(self) -> None:
        self.action_stop_worker()

    @on(Button.Pressed, "#toggle-pause")
    def _toggle(self) -> None:
        self.app.action_toggle_pause()

    @on(Button.Pressed, "#machine-pause")
    def _machine_pause(self) -> None:
        if machine_state(self.app.snapshot) == PAUSED:
            self.action_resume_machine()
        else:
            self.action_pause_machine()

    @on(Button.Pressed, "#abort-job")
    def _abort(self) -> None:
        self.action_abort_job()
