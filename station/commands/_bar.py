"""A progress bar on a stream for the machine commands (a ``planner.progress.Progress``).

On a terminal it redraws one line (``\\r``); otherwise (a log file, a test) it prints a line at
each new tenth of the work and at every new stage, so the output stays short and readable.
"""

from __future__ import annotations

from typing import TextIO

WIDTH = 30


class ProgressBar:
    def __init__(self, stream: TextIO):
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self._stage = ""
        self._tenth = -1
        self._open = False

    def __call__(self, stage: str, fraction: float | None, message: str) -> None:
        if self.tty:
            filled = int(WIDTH * (fraction or 0.0))
            bar = "#" * filled + "." * (WIDTH - filled)
            pct = "" if fraction is None else f"{100 * fraction:5.1f}%"
            self.stream.write(f"\r{stage:<9} [{bar}] {pct} {message}\x1b[K")
            self.stream.flush()
            self._open = True
            return
        tenth = -1 if fraction is None else int(fraction * 10)
        if stage != self._stage or tenth != self._tenth:
            self._stage, self._tenth = stage, tenth
            pct = "    " if fraction is None else f"{100 * fraction:3.0f}%"
            print(f"{stage:<9} {pct} {message}", file=self.stream, flush=True)

    def note(self, text: str) -> None:
        self.done()
        print(text, file=self.stream, flush=True)

    def done(self) -> None:
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False
