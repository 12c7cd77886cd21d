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
    """Prints ``[  1.23s] stage  45%  message`` lines to a stream (stderr by default)."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.monotonic()

    def __call__(self, stage: str, fraction: float | None, message: str) -> None:
        pct = "    " if fraction is None else f"{100 * fraction:3.0f}%"
        dt = time.monotonic() - self.t0
        print(f"[{dt:7.2f}s] {stage:<10} {pct} {message}", file=self.stream, flush=True)
