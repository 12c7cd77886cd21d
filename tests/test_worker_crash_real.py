"""kill -9 of a real ``knit-station worker`` (real planner child, session and simulator) while
planning and while knitting the bundled sleeve; the next worker finds the job interrupted and
the queue paused, and after the operator's retry (from the recorded course) it is knitted once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from station.cli import main
from station.data import DEMO_MESH
from station.jobs import JobState
from station.queue import JobQueue
from station.worker import data_root_lock_holder

S = JobState
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.integration
@pytest.mark.parametrize("stage", ["planning", "knitting"])
def test_kill_9_of_the_real_worker(tmp_path, stage, capsys):
    root = tmp_path / "data"
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'data_root = "{root}"\n[machine]\nsim_speed = 20\n')
    assert main(["queue", "--config", str(cfg), "add", str(DEMO_MESH), "--name", "s"]) == 0
    proc = subprocess.Popen([sys.executable, "-m", "station.cli", "worker", "--config",
                             str(cfg), "--unattended"], cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with JobQueue(root) as q:
            deadline = time.monotonic() + 120
            while not (q.get(1).state is S(stage) and (stage != "knitting" or
                                                        q.get(1).last_course >= 5)):
                assert proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    while data_root_lock_holder(root) is not None:
        time.sleep(0.05)
    assert main(["worker", "--config", str(cfg), "--once"]) == 0
    with JobQueue(root) as q:
        job = q.get(1)
        assert job.state is S.INTERRUPTED and q.paused
        course = job.last_course
    retry = ["queue", "--config", str(cfg), "retry", "1"]
    if stage == "knitting":
        assert course >= 5
        retry += ["--from-course", str(course)]
    assert main(retry) == 0
    assert main(["queue", "--config", str(cfg), "resume"]) == 0
    assert main(["worker", "--config", str(cfg), "--once"]) == 0
    with JobQueue(root) as q:
        job = q.get(1)
        assert job.state is S.DONE and job.copies_done == 1
        assert job.last_course == job.total_courses
        assert [h.new for h in q.history(1)].count(S.DONE) == 1
        if stage == "knitting":
            assert f"knitting from course {course}" in [h.reason for h in q.history(1)]
