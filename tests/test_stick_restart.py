"""kill -9 of a real ``knit-station worker`` process while it exports to a stick, then a
restart: the job was never held, so the new worker exports it again; the stick ends with the
whole file, its manifest entry, and no temporary of the dead writer."""

from __future__ import annotations

import os
import signal
import time

from worker_proc import planned_job, start_worker

from station.jobs import JobState
from station.queue import JobQueue
from station.stick.manifest import MANIFEST, read_manifest
from station.worker import data_root_lock_holder

S = JobState


def test_kill_9_while_exporting_then_restart(tmp_path):
    cfg = planned_job(tmp_path, courses=1500, width=60)  # a program that takes a while to check
    root, stick = tmp_path / "data", tmp_path / "stick"
    stick.mkdir()
    port = f"folder://{stick}"
    proc = start_worker(cfg, port)
    try:
        with JobQueue(root) as q:
            deadline = time.monotonic() + 60
            while (q.machine_status() or (0, {}))[1].get("stage") != "exporting":
                assert proc.poll() is None, proc.stderr.read()
                assert time.monotonic() < deadline, "the worker never started exporting"
                time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    deadline = time.monotonic() + 10
    while data_root_lock_holder(root) is not None and time.monotonic() < deadline:
        time.sleep(0.02)
    with JobQueue(root) as q:
        assert q.get(1).state is S.PLANNED  # nothing lost: not held, not half exported
        dat = (q.folder(q.get(1)) / "program.dat").read_bytes()
    if (stick / "tube-1.dat").exists():  # killed after the rename: the whole file
        assert (stick / "tube-1.dat").read_bytes() == dat
    proc = start_worker(cfg, port, "--once")
    assert proc.wait(120) == 0, proc.stderr.read()
    with JobQueue(root) as q:
        assert q.get(1).state is S.EXPORTED
    assert sorted(os.listdir(stick)) == [MANIFEST, "tube-1.dat"]
    assert (stick / "tube-1.dat").read_bytes() == dat
    assert read_manifest(stick)[0].size == len(dat)
