"""Log screen: the shared log (worker, planner, machine, queue, ui) as it grows, in local
time (the operator's clock, not UTC)."""

from __future__ import annotations

import time

from rich.text import Text
from textual.app import ComposeResult
from textual.widgets import Header, RichLog

from station.queue import LogEntry
from station.tui.screens.base import StationScreen, station_footer
from station.tui.snapshot import Snapshot
from station.tui.widgets.banner import NotifyBanner

LEVEL_STYLE = {"info": "", "warning": "yellow", "error": "bold red"}


def log_line(entry: LogEntry) -> str:
    stamp = time.strftime("%H:%M:%S", time.localtime(entry.at))
    job = f" job {entry.job_id}" if entry.job_id is not None else ""
    return f"{stamp} {entry.level:<7} {entry.source:<8}{job}: {entry.message}"


class LogScreen(StationScreen):
    def __init__(self) -> None:
        super().__init__()
        self.last_id = 0

    def compose(self) -> ComposeResult:
        yield Header()
        yield NotifyBanner()
        yield RichLog(id="log", wrap=True, markup=False, highlight=False, max_lines=5000)
        yield station_footer()

    def show(self, snap: Snapshot) -> None:
        log = self.query_one(RichLog)
        for entry in self.app.queue.logs(after=self.last_id):
            self.last_id = entry.id
            log.write(Text(log_line(entry), style=LEVEL_STYLE.get(entry.level, "")))
