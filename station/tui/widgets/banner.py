"""A banner across the top of every screen for a finished job or a fault: three rows, full
width, in a colour seen from across the room; it stays until the operator dismisses it (b or a
click)."""

from __future__ import annotations

from textual import events
from textual.widgets import Static

from station.tui.notify import StationEvent


class NotifyBanner(Static):
    DEFAULT_CSS = """
    NotifyBanner { height: 3; width: 100%; content-align: center middle; text-style: bold;
                   display: none; }
    NotifyBanner.-shown { display: block; }
    NotifyBanner.-done { background: $success; color: $text; }
    NotifyBanner.-fault, NotifyBanner.-failed { background: $error; color: $text; }
    """

    def show(self, event: StationEvent | None) -> None:
        self.set_class(event is not None, "-shown")
        for kind in ("done", "fault", "failed"):
            self.set_class(event is not None and event.kind == kind, f"-{kind}")
        if event is not None:
            self.update(f"{event.headline}\n{event.message}\n(b: dismiss)")

    def on_click(self, event: events.Click) -> None:
        self.app.action_dismiss_banner()
