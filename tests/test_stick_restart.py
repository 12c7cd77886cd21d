"""kill -9 of a real ``knit-station worker`` process while it exports to a stick, then a
restart: the job was never held, so the new worker exports it again; the stick ends with the
whole file, its manifest entry, and no temporary of the dead writer."""

from __future__ import annotations

import os

from worker_proc import kill_9_when, planned_job, start_worker

from station.jobs import JobState
from station.queue import JobQueue
from station.stick.manifest import MANIFEST, read_manifest

S = JobState


def test_kill_9_while_exporting_then_restart(tmp_path):
    cfg = planned_job(tmp_path, courses=1500, width=60)  # a program that takes a while to check
    root, stick = tmp_path / "data", tmp_path / "stick"
    stick.mkdir()
    port = f"folder://{stick}"
    with JobQueue(root) as watch:
        def exporting(job) -> bool:
            return (watch.machine_status() or (0, {}))[1].get("stage") == "exporting"

        kill_9_when(start_worker(cfg, port), root, exporting)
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
