"""Helpers the UI tests share: wait for a condition while the app runs, press a button only
once it can take the press, read a widget's text, a two-loop mesh for the job dialog."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from textual.widgets import Button

from station.data import DEMO_MESH


async def wait_for(pilot, condition, timeout: float = 20.0, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"{what} not reached in {timeout} s"
        await pilot.pause(0.05)


async def click(pilot, selector: str, timeout: float = 5.0) -> None:
    """Click the button ``selector`` on the current screen once it takes a press: enabled, and
    out of the 0.2 s "active" effect of its last press, during which Textual swallows clicks
    (``Button.active_effect_duration``, Textualize/textual#5058)."""
    button = pilot.app.screen.query_one(selector, Button)
    await wait_for(pilot, lambda: not button.disabled and not button.has_class("-active"),
                   timeout, f"{selector} ready")
    await pilot.click(selector)
    await pilot.pause()


def text_of(widget) -> str:
    return str(widget.render())


def two_loop_mesh(folder: Path, name: str = "tube.obj") -> Path:
    """The bundled sleeve (280 vertices, loops 0 and 1) under ``folder/name``."""
    path = Path(folder) / name
    shutil.copy(DEMO_MESH, path)
    return path


def to_knitting(queue, job_id: int) -> None:
    """Walk a queued job through the worker's states up to ``knitting`` (no worker runs)."""
    from station.jobs import JobState as S

    for state in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        queue.transition(job_id, state, "test")


async def dialog_read(pilot) -> None:
    """Wait until the job dialog on screen has read its mesh."""
    dialog = pilot.app.screen
    await wait_for(pilot, lambda: dialog.info is not None, what="mesh read")
    await pilot.pause()
