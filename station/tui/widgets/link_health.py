"""Link-health counters (bytes, frames, retransmits, CRC errors, RTT) from the worker status,
in two columns so the panel is no taller than the machine panel beside it on 24 rows."""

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
        cells = [(k, _fmt(v)) for k, v in sorted(counters.items())]
        half = (len(cells) + 1) // 2
        columns = [cells[:half], cells[half:]]
        widths = [(max((len(k) for k, _ in c), default=0), max((len(v) for _, v in c),
                                                              default=0)) for c in columns]
        lines = []
        for i in range(half):
            parts = [f"{c[i][0]:<{kw}} {c[i][1]:>{vw}}" for c, (kw, vw) in
                     zip(columns, widths, strict=True) if i < len(c)]
            lines.append("  ".join(parts))
        self.update("\n".join(lines))
