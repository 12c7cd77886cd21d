"""``KnitStationApp``: modes (machine, queue, planner, log, shop), global keys, and the poll that
turns the queue database into a ``Snapshot`` the screens draw from.

The app owns one ``JobQueue`` connection for the operator's actions; an embedded worker (``w``)
runs in a thread with its own connection, built by the injected ``worker_factory``. If another
process holds the worker lock, the app only shows what that worker publishes.

The poll is cheap when nothing happens: it compares the database's change mark
(``JobQueue.change_mark``) and the worker lock holder with the last ones and reads the queue
only when one of them moved. A job that finishes or fails rings the bell, raises a banner on
every screen and runs the configured ``[ui] notify_command`` (``station.tui.notify``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from textual.app import App
from textual.binding import Binding
from textual.reactive import reactive
from textual.worker import Worker as TextualWorker

from planner.errors import KnitStationError
from planner.text import plural
from station.config import StationConfig
from station.queue import JobQueue, open_queue
from station.tui.notify import StationEvent, events_between, run_hook
from station.tui.screens.dialogs import ConfirmDialog
from station.tui.screens.log import LogScreen
from station.tui.screens.machine import MachineScreen
from station.tui.screens.planner import PlannerScreen
from station.tui.screens.queue import QueueScreen
from station.tui.screens.shop import ShopScreen
from station.tui.snapshot import Snapshot, read_snapshot
from station.worker import Worker, data_root_lock_holder

WorkerFactory = Callable[[JobQueue], Worker]


class KnitStationApp(App):
    TITLE = "knit station"
    CSS_PATH = "app.tcss"
    MODES = {"machine": MachineScreen, "queue": QueueScreen, "planner": PlannerScreen,
             "log": LogScreen, "shop": ShopScreen}
    DEFAULT_MODE = "machine"
    BINDINGS = [
        # 1-4 are the screens' own first bindings (StationScreen); F1-F4 do the same from
        # inside a text field, where digits are the field's
        Binding("f1", "switch_mode('machine')", "Machine", show=False, priority=True),
        Binding("f2", "switch_mode('queue')", "Queue", show=False, priority=True),
        Binding("f3", "switch_mode('planner')", "Planner", show=False, priority=True),
        Binding("f4", "switch_mode('log')", "Log", show=False, priority=True),
        Binding("b", "dismiss_banner", "Dismiss", show=False),
        # the shop screen: not in the footer (80×24 keeps the four screen keys visible)
        Binding("5", "switch_mode('shop')", "Shop", show=False),
        Binding("f5", "switch_mode('shop')", "Shop", show=False, priority=True),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    # watchers run only when the snapshot differs from the last one (records compare by value)
    snapshot: reactive[Snapshot] = reactive(Snapshot)

    def __init__(self, config: StationConfig, *, worker_factory: WorkerFactory | None = None,
                 plan_run: Callable | None = None, poll_interval: float = 0.25,
                 browse_root: Path | None = None, start_worker: bool = False):
        super().__init__()
        self.config = config
        self.queue = open_queue(config)
        self.worker_factory = worker_factory
        self.plan_run = plan_run
        self.poll_interval = poll_interval
        self.browse_root = browse_root or Path.cwd()
        self._start_worker_on_mount = start_worker
        self.station_worker: Worker | None = None
        self._thread: TextualWorker | None = None
        self._mark: tuple | None = None  # (change mark, lock holder) of the last read
        self.reads = 0  # how often the queue was read (the soak test reads it)
        self.banner: StationEvent | None = None
        self.worker_error = ""  # why the embedded worker last stopped, if it crashed
        self.notified: list[StationEvent] = []
        self._closed = False  # the queue connection is closed: quitting

    def on_mount(self) -> None:
        self.refresh_snapshot()
        self.set_interval(self.poll_interval, self.poll)
        if self._start_worker_on_mount:
            self.action_start_worker()

    def poll(self) -> None:
        """Read the queue only if the database or the worker lock changed since last time."""
        if self._closed:
            return
        mark = (self.queue.change_mark(), data_root_lock_holder(self.queue.data_root))
        if mark != self._mark:
            self.refresh_snapshot(mark)

    def refresh_snapshot(self, mark: tuple | None = None) -> None:
        if self._closed:
            return
        self._mark = mark or (self.queue.change_mark(),
                              data_root_lock_holder(self.queue.data_root))
        self.reads += 1
        old = self.snapshot
        new = read_snapshot(self.queue, previous=old)
        if old.jobs:  # the first read after start-up reports nothing that happened before
            for event in events_between(old, new):
                self._announce(event)
        self.snapshot = new

    # -- notification -------------------------------------------------------------------------

    def _announce(self, event: StationEvent) -> None:
        self.notified.append(event)
        self.banner = event
        self.bell()
        self.queue.log("ui", f"{event.headline}: {event.message}",
                       level="info" if event.kind == "done" else "error", job_id=event.job_id)
        try:
            run_hook(self.config.notify_command, event)
        except KnitStationError as exc:
            self.notify(str(exc), title="Notify", severity="error", timeout=10)
        self._redraw()

    def action_dismiss_banner(self) -> None:
        self.banner = None
        self._redraw()

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "dismiss_banner":
            return self.banner is not None
        return True

    def _redraw(self) -> None:
        """The banner changed: the shown screen draws now, the others when next shown."""
        for stack in self._screen_stacks.values():
            for screen in stack:
                redraw = getattr(screen, "redraw", None)
                if redraw is not None:
                    redraw()

    # -- embedded worker ----------------------------------------------------------------------

    def can_start_worker(self) -> bool:
        return self.worker_factory is not None and self.snapshot.worker_pid is None and \
            self.station_worker is None

    def can_stop_worker(self) -> bool:
        return self.station_worker is not None and not self.station_worker.stopping

    def action_start_worker(self) -> None:
        if not self.can_start_worker():
            why = "a worker is already running" if self.snapshot.worker_pid or \
                self.station_worker else "this UI was started without a machine worker"
            self.notify(why, title="Worker", severity="warning")
            return
        queue = open_queue(self.config)
        try:
            self.station_worker = self.worker_factory(queue)
        except KnitStationError as exc:
            queue.close()
            self.notify(str(exc), title="Worker", severity="error", timeout=10)
            return
        self.worker_error = ""
        worker = self.station_worker

        def run() -> None:
            try:
                worker.run()
            finally:
                queue.close()

        self._thread = self.run_worker(run, thread=True, group="station-worker",
                                       name="station-worker", exit_on_error=False)

    def confirm_start_worker(self) -> None:
        """``w``: a key press alone must not start the machine; ask first."""
        if not self.can_start_worker():
            self.action_start_worker()  # says why not
            return
        pending = len([j for j in self.snapshot.jobs if j.state.value in ("queued",
                                                                           "planned")])
        self.push_screen(ConfirmDialog(
            f"Start the worker? It plans and knits the waiting {plural(pending, 'job')} on "
            f"{self.config.machine_port}.", yes="Start worker", danger=False),
            lambda yes: self.action_start_worker() if yes else None)

    def on_worker_state_changed(self, event: TextualWorker.StateChanged) -> None:
        if event.worker is self._thread and event.worker.is_finished:
            if event.worker.error is not None:
                err = event.worker.error
                self.worker_error = f"{type(err).__name__}: {err}"
                self.notify(f"worker stopped: {self.worker_error}", title="Worker crashed",
                            severity="error", timeout=30)
            self.station_worker = None
            self._thread = None
            self.refresh_snapshot()

    def action_stop_worker(self) -> None:
        if self.station_worker is not None:
            self.station_worker.request_stop("stopped from the UI")

    def action_toggle_pause(self) -> None:
        if self.queue.paused:
            self.queue.resume("resumed from the UI")
        else:
            self.queue.pause("paused from the UI")
        self.refresh_snapshot()

    def request_machine(self, action: str, reason: str) -> None:
        try:
            self.queue.request_machine(action, reason)
        except KnitStationError as exc:
            self.notify(str(exc), title="Machine", severity="error")
        self.refresh_snapshot()

    def on_unmount(self) -> None:
        # a thread cannot be cancelled: ask the station worker to stop, or exit would wait
        self.action_stop_worker()

    async def action_quit(self) -> None:
        self.action_stop_worker()
        if self._thread is not None:
            await self.workers.wait_for_complete([self._thread])
        self._closed = True
        self.queue.close()
        self.exit()
