"""Stick panel: a ``drive://`` (or ``folder://``) machine shown as what it is, a USB stick:
mounted or not, free space, and the files of ours on it (from its ``knit-station.json``)."""

from __future__ import annotations

from textual.widgets import Static

from station.stick.status import StickStatus, size_text


class StickPanel(Static):
    DEFAULT_CSS = """
    StickPanel { border: round $accent; padding: 0 1; height: auto; }
    StickPanel.-hidden { display: none; }
    """

    def on_mount(self) -> None:
        self.border_title = "USB stick"

    def show(self, status: StickStatus | None) -> None:
        """``None``: the machine is not a stick (the panel hides)."""
        self.set_class(status is None, "-hidden")
        if status is None:
            return
        if not status.mounted:
            self.update(f"stick    not mounted: {status.problem}")
            return
        lines = [f"stick    {status.state} at {status.folder}"
                 + (f" - {status.problem}" if status.problem else ""),
                 f"room     {size_text(status.free)} free of {size_text(status.total)}",
                 f"ours     {len(status.files)} file(s)"]
        for e in status.files:
            job = f"job {e.job} {e.job_name}" if e.job is not None else "a file"
            lines.append(f"  {e.name:<21} {job:<18} {e.courses:>6} courses  {e.written}")
        self.update("\n".join(lines))
