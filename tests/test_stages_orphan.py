"""kill -9 of the process that runs a planning child: the child dies with it and writes nothing
more into the job folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent

PARENT = """
import sys
sys.path.insert(0, {tests!r})
from pathlib import Path
from planner.pipeline import PlanParams
from station.stages import PlanRequest, ProcessPlanRunner
from _orphan_stage import slow_stage
folder = Path({folder!r})
req = PlanRequest(folder, folder / "mesh.obj", PlanParams(start=(0,)), None)
ProcessPlanRunner().run(slow_stage, req, lambda *a: None, lambda: False)
"""


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return True
    return state in ("Z", "X")  # a zombie nobody reaped in a container is dead too


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl death signal is Linux")
def test_planning_child_dies_with_a_killed_worker(tmp_path):
    script = PARENT.format(tests=str(TESTS), folder=str(tmp_path))
    parent = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "pid").exists() or not (tmp_path / "pid").read_text():
            assert parent.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        child = int((tmp_path / "pid").read_text())
    finally:
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
    deadline = time.monotonic() + 5
    while not _gone(child):
        assert time.monotonic() < deadline, "the planning child outlived its killed parent"
        time.sleep(0.02)
    time.sleep(2.5)  # past the moment the stage would have written
    assert not (tmp_path / "late.txt").exists()
