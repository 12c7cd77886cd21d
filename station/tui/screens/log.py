"""Log screen: the shared log (worker, planner, machine, queue) as it grows."""

from __future__ import annotations

import time

from rich.text import Text
from textual.app import ComposeResult
from textual.screen import Screen
from textual.widgets import Footer, Header, RichLog

from station.tui.snapshot import Snapshot

LEVEL_STYLE = {"info": "", "warning": "yellow", "error": "bold red"}


class LogScreen(Screen):
    def __init__(self) -> None:
        super().__init__()
        self.last_id = 0

    def compose(self) -> ComposeResult:
        yield Header()
        yield RichLog(id="log", wrap=True, markup=False, highlight=False)
        yield Footer()

    def on_mount(self) -> None:
        self.watch(self.app, "snapshot", self.show, init=True)

    def show(self, snap: Snapshot) -> None:
        log = self.query_one(RichLog)
        for entry in self.app.queue.logs(after=self.last_id):
            self.last_id = entry.id
            stamp = time.strftime("%H:%M:%S", time.gmtime(entry.at))
            job = f" job {entry.job_id}" if entry.job_id is not None else ""
            line = f"{stamp} {entry.level:<7} {entry.source:<8}{job}: {entry.message}"
            style = LEVEL_STYLE.get(entry.level, "")
            log.write(Text(line, style=style))
