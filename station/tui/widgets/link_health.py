"""Link-health counters (bytes, frames, retransmits, CRC errors, RTT) from the worker status."""

from __future__ import annotations

from textual.widgets import Static

from station.tui.snapshot import Snapshot


def _fmt(value) -> str:
    if isinstance(value, float) and not value.is_integer():
        return f"{value:.3f}"
    return f"{int(value):,}" if isinstance(value, int | float) else str(value)


class LinkHealth(Static):
    DEFAULT_CSS = "LinkHealth { border: round $accent; padding: 0 1; height: auto; }"

    def on_mount(self) -> None:
        self.border_title = "Link health"

    def show(self, snap: Snapshot) -> None:
        counters = snap.link.get("counters") or {}
        if not counters:
            self.update("no counters yet (no link open)")
            return
        width = max(len(k) for k in counters)
        self.update("\n".join(f"{k:<{width}}  {_fmt(v):>12}" for k, v in sorted(counters.items())))
