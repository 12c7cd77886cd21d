"""A planning stage for tests/test_stages_orphan.py (importable by a spawned child)."""

from __future__ import annotations

import os
import time


def slow_stage(request, progress):
    (request.folder / "pid").write_text(str(os.getpid()))
    time.sleep(2.0)  # no progress messages: a dead parent is not noticed through the pipe
    (request.folder / "late.txt").write_text("written after the worker died")
    raise RuntimeError("unreachable in the test")
