"""Progress reporting for long work (planner stages, scheduling, uploads, knitting).

A ``Progress`` is any callable ``progress(stage, fraction, message)``; ``fraction`` is in
[0, 1] or ``None`` when the amount of work is unknown. The CLI passes one that prints to stderr,
the TUI one that posts a message to its widgets; library code never prints.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

Progress = Callable[[str, "float | None", str], None]


def no_progress(stage: str, fraction: float | None, message: str) -> None:
    """A ``Progress`` that ignores every report (the default for library calls)."""


class StderrProgress:
    """Prints ``[  1.23s] stage  45%  message`` lines to a stream (stderr by default).

    On a terminal every report is printed. Elsewhere (a log file, a pipe, CI) a stage prints at
    most one line per ``interval`` seconds: the newest report is held back and printed when the
    interval has passed, when another stage starts, or on ``flush()``, which a command calls
    when its work is done so the last stage ends with its last message. (Not at collection:
    after a failure the error line must stay the last line.)"""

    def __init__(self, stream: TextIO | None = None, *, interval: float = 1.0,
                 live: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.monotonic()
        if live is None:
            isatty = getattr(self.stream, "isatty", None)
            live = bool(isatty and isatty())
        self.live = live
        self.interval = interval
        self._held: dict = {"stage": None, "line": None, "printed": -float("inf"),
                            "stream": self.stream}

    def __call__(self, stage: str, fraction: float | None, message: str) -> None:
        pct = "    " if fraction is None else f"{100 * fraction:3.0f}%"
        now = time.monotonic()
        line = f"[{now - self.t0:7.2f}s] {stage:<10} {pct} {message}"
        if self.live:
            print(line, file=self.stream, flush=True)
            return
        held = self._held
        if stage != held["stage"]:
            _print_held(held)
            held.update(stage=stage, printed=now)  # the interval counts from the stage's start
        held["line"] = line
        if now - held["printed"] >= self.interval:
            _print_held(held)
            held["printed"] = now

    def flush(self) -> None:
        """Print the report held back, if any (the end of the last stage)."""
        _print_held(self._held)


def _print_held(held: dict) -> None:
    if held["line"] is not None:
        try:
            print(held["line"], file=held["stream"], flush=True)
        except ValueError:  # the stream was closed first (interpreter exit)
            pass
        held["line"] = None
