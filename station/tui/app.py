"""``KnitStationApp``: modes (machine, queue, planner, log, shop), global keys, and the poll that
turns the queue database into a ``Snapshot`` the screens draw from.

The app owns one ``JobQueue`` connection for the operator's actions; an embedded worker (``w``)
runs in a thread with its own connection, built by the injected ``worker_factory``. If another
process holds the worker lock, the app only shows what that worker publishes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from textual.app import App
from textual.binding import Binding
from textual.reactive import reactive
from textual.worker import Worker as TextualWorker

from planner.errors import KnitStationError
from station.config import StationConfig
from station.queue import JobQueue, open_queue
from station.tui.screens.log import LogScreen
from station.tui.screens.machine import MachineScreen
from station.tui.screens.planner import PlannerScreen
from station.tui.screens.queue import QueueScreen
from station.tui.screens.shop import ShopScreen
from station.tui.snapshot import Snapshot, read_snapshot
from station.worker import Worker

WorkerFactory = Callable[[JobQueue], Worker]


class KnitStationApp(App):
    TITLE = "knit station"
    CSS_PATH = "app.tcss"
    MODES = {"machine": MachineScreen, "queue": QueueScreen, "planner": PlannerScreen,
             "log": LogScreen, "shop": ShopScreen}
    DEFAULT_MODE = "machine"
    BINDINGS = [
        Binding("1", "switch_mode('machine')", "Machine"),
        Binding("2", "switch_mode('queue')", "Queue"),
        Binding("3", "switch_mode('planner')", "Planner"),
        Binding("4", "switch_mode('log')", "Log"),
        # not in the footer yet: the footer is being reworked (issue 12) and its snapshots
        # would all move; README and the ui command name the key
        Binding("5", "switch_mode('shop')", "Shop", show=False),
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

    def on_mount(self) -> None:
        self.refresh_snapshot()
        self.set_interval(self.poll_interval, self.refresh_snapshot)
        if self._start_worker_on_mount:
            self.action_start_worker()

    def refresh_snapshot(self) -> None:
        self.snapshot = read_snapshot(self.queue)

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
        worker = self.station_worker

        def run() -> None:
            try:
                worker.run()
            finally:
                queue.close()

        self._thread = self.run_worker(run, thread=True, group="station-worker",
                                       name="station-worker", exit_on_error=False)

    def on_worker_state_changed(self, event: TextualWorker.StateChanged) -> None:
        if event.worker is self._thread and event.worker.is_finished:
            if event.worker.error is not None:
                self.notify(f"worker stopped: {event.worker.error}", title="Worker",
                            severity="error", timeout=10)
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

    def on_unmount(self) -> None:
        # a thread cannot be cancelled: ask the station worker to stop, or exit would wait
        self.action_stop_worker()

    async def action_quit(self) -> None:
        self.action_stop_worker()
        if self._thread is not None:
            await self.workers.wait_for_complete([self._thread])
        self.queue.close()
        self.exit()
