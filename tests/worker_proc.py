"""A real ``knit-station worker`` process for end-to-end tests: a data root with one job
already planned (a tube program encoded to .dat), started, and killed with SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from drivers.shima import encode_dat
from planner.knitout.reader import parse_knitout
from simulators.samples import tube_program
from station.jobs import JobState
from station.queue import JobQueue
from station.worker import data_root_lock_holder

S = JobState
ROOT = Path(__file__).resolve().parents[1]


def planned_job(tmp_path: Path, courses: int = 40, width: int = 4, copies: int = 1) -> Path:
    """A data root holding one planned job whose program.dat is a tube; returns the config."""
    root = tmp_path / "data"
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    dat = encode_dat(parse_knitout(tube_program(width, courses)))
    with JobQueue(root) as q:
        job = q.add(mesh, name="tube", copies=copies)
        q.transition(job.id, S.PLANNING, "planned by the test")
        (q.folder(job) / "program.dat").write_bytes(dat)
        q.transition(job.id, S.PLANNED, "planned by the test", artefacts={"dat": "program.dat"},
                     total_courses=2 * courses + 2)
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'data_root = "{root}"\n[worker]\npoll_seconds = 0.05\n')
    return cfg


def add_planned_tubes(q: JobQueue, mesh: Path, n: int, courses: int = 30) -> list[int]:
    """``n`` jobs planned as ``courses``-course tubes (program.dat with its hash recorded)."""
    from station.queue.hashes import file_hash

    dat = encode_dat(parse_knitout(tube_program(4, courses)))
    ids = []
    for i in range(n):
        job = q.add(mesh, name=f"tube{i}")
        q.transition(job.id, S.PLANNING, "planned by the test")
        path = q.folder(job) / "program.dat"
        path.write_bytes(dat)
        q.transition(job.id, S.PLANNED, "planned by the test", artefacts={"dat": "program.dat"},
                     total_courses=2 * courses + 2,
                     hashes=job.hashes | {"program.dat": file_hash(path)})
        ids.append(job.id)
    return ids


def start_worker(cfg: Path, port: str, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "station.cli", "worker", "--config", str(cfg),
                             "--port", port, "--unattended", *extra], cwd=ROOT,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def kill_9_when(proc: subprocess.Popen, root: Path, reached, limit: float = 60.0) -> None:
    """SIGKILL the worker's process group once ``reached(job)`` holds for job 1."""
    try:
        with JobQueue(root) as q:
            deadline = time.monotonic() + limit
            while not reached(q.get(1)):
                if proc.poll() is not None:
                    raise AssertionError(f"worker exited early: {proc.stderr.read()}")
                assert time.monotonic() < deadline, "the worker never got there"
                time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)
    deadline = time.monotonic() + 10
    while data_root_lock_holder(root) is not None and time.monotonic() < deadline:
        time.sleep(0.02)


def journal(path: Path) -> list[dict]:
    """The simulator's journal lines (starts, finishes, faults)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line]
