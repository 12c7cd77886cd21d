"""Shop screen: every station on this queue (machine, state, job and course, last heartbeat,
jobs done today), as ``knit-station shop`` prints it. Redrawn when the snapshot changes and
every second while shown (heartbeat ages move while nothing else does)."""

from __future__ import annotations

import time

from textual.app import ComposeResult
from textual.widgets import DataTable, Header, Label

from planner.errors import KnitStationError
from planner.text import plural
from station.tui.screens.base import StationScreen, station_footer
from station.tui.snapshot import Snapshot
from station.tui.widgets.banner import NotifyBanner

COLUMNS = ("station", "machine", "state", "job", "course", "heartbeat", "done today")


class ShopScreen(StationScreen):
    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        yield Label("", id="shop-state")
        yield DataTable(id="stations", cursor_type="row", zebra_stripes=True)
        yield station_footer()

    def on_mount(self) -> None:
        super().on_mount()
        self.query_one(DataTable).add_columns(*COLUMNS)
        self.set_interval(1.0, self._tick)

    def _tick(self) -> None:
        if self.is_current:  # hidden screens do no work
            self.show(self.app.snapshot)

    def show(self, snap: Snapshot) -> None:
        label = self.query_one("#shop-state", Label)
        try:
            rows = self.app.queue.stations()
        except KnitStationError as exc:  # the shop database went away: say so, keep going
            label.update(f"stations unavailable: {exc}")
            return
        now = time.time()
        label.update(f"{self.app.queue.url.shown}: {plural(len(rows), 'station')}, "
                     f"{sum(r.live for r in rows)} live")
        table = self.query_one(DataTable)
        table.clear()
        for r in rows:
            job = f"{r.job_id} {r.job_name}" if r.job_id is not None else "-"
            table.add_row(r.name, r.machine, r.shown_state, job,
                          "-" if r.course is None else str(r.course),
                          f"{now - r.heartbeat:.0f} s ago", str(r.done_today), key=r.name)
