"""kill -9 of the worker (and its planning child) at each stage: the job becomes interrupted
(or, caught sending, is sent again once the machine says it knits nothing), the queue starts
paused, the job can be resumed, nothing is lost and nothing is done twice."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from test_worker_flow import ScriptedLink, make_worker

from station.jobs import JobState
from station.queue import JobQueue
from station.worker import data_root_lock_holder

S = JobState
ROOT = Path(__file__).resolve().parents[1]

_WORKER = textwrap.dedent("""
    import os, sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[3])
    from test_worker_flow import ScriptedLink, recorded_plan
    from station.queue import JobQueue
    from station.stages import ProcessPlanRunner
    from station.worker import Worker, WorkerOptions
    root, stage = Path(sys.argv[1]), sys.argv[2]
    ahead = stage == "planning-ahead"  # first knits while second is planned ahead
    os.environ["KS_TEST_PLAN_DELAY"] = "60" if stage in ("planning", "planning-ahead") else "0"
    if ahead:
        os.environ["KS_TEST_PLAN_DELAY_ONLY"] = "second"
    link = ScriptedLink(root / "knits.log", upload_delay=60 if stage == "transferring" else 0,
                        course_delay=60 if stage in ("knitting", "planning-ahead") else 0)
    if stage == "planned":
        link.state = "knitting"  # machine busy: the worker waits with the job planned
    Worker(JobQueue(root), plan=recorded_plan, connect=lambda: link,
           runner=ProcessPlanRunner(start_method="fork"),
           options=WorkerOptions(poll_seconds=0.01, unattended=True, plan_ahead=ahead)).run()
""")


def kill_worker_when(tmp_path, stage, reached) -> tuple[Path, int, int]:
    """Queue jobs first and second, start the worker script, kill -9 it (and its planning
    child) once ``reached(queue, first, second)`` holds; returns (root, first id, second id)."""
    root = tmp_path / "data"
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with JobQueue(root) as q:
        first = q.add(mesh, name="first")
        second = q.add(mesh, name="second")
    script = tmp_path / "worker.py"
    script.write_text(_WORKER)
    proc = subprocess.Popen([sys.executable, str(script), str(root), stage, str(ROOT / "tests")],
                            cwd=ROOT, start_new_session=True)
    try:
        with JobQueue(root) as q:
            deadline = time.monotonic() + 30
            while not reached(q, first.id, second.id):
                assert proc.poll() is None, "worker exited early"
                assert time.monotonic() < deadline, f"never reached {stage}"
                time.sleep(0.02)
            time.sleep(0.1)  # let it settle inside the stage
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the worker and its planning child
        proc.wait(10)
    deadline = time.monotonic() + 10  # a forked child shares the lock until it is reaped
    while data_root_lock_holder(root) is not None and time.monotonic() < deadline:
        time.sleep(0.02)
    return root, first.id, second.id


@pytest.mark.parametrize("stage", ["planning", "planned", "transferring", "knitting"])
def test_kill_9_at_each_stage(tmp_path, stage):
    root, first_id, second_id = kill_worker_when(
        tmp_path, stage, lambda q, a, b: q.get(a).state is S(stage))
    first, second = SimpleNamespace(id=first_id), SimpleNamespace(id=second_id)

    with JobQueue(root) as q:
        link = ScriptedLink(tmp_path / "knits.log")
        summary = make_worker(q, link).run()
        j = q.get(first.id)
        if stage == "planned":  # a runnable state: nothing was held, nothing to recover
            assert summary.recovered == [] and j.state is S.DONE
        elif stage == "transferring":  # the machine (asked) knits nothing: sent again, knitted
            assert summary.recovered == [] and summary.reconciled == [first.id]
            assert j.state is S.DONE and not q.paused
            assert any("was transferring" in h.reason and "sending it again" in h.reason
                       for h in q.history(first.id))
        else:
            assert summary.recovered == [first.id]
            assert j.state is S.INTERRUPTED and f"was {stage}" in j.reason
            if stage == "knitting":  # the stand-in machine holds nothing: no course invented
                assert "machine state unknown" in j.reason and "course" not in j.reason
            assert q.paused and summary.done == []
            assert q.get(second.id).state is S.QUEUED  # not lost, not started
            q.retry(first.id)
            q.resume()
            summary = make_worker(q, link).run()
        assert q.get(first.id).state is S.DONE and q.get(second.id).state is S.DONE
    knitted = (tmp_path / "knits.log").read_text().split("\n")
    assert sorted(filter(None, knitted)) == [f"knitted job{first.id:05d}.dat",
                                             f"knitted job{second.id:05d}.dat"]
    plans = (root / "plans.log").read_text().split()
    assert sorted(plans) == ["first", "second"]  # each planned once (a killed plan left no mark)
    assert not (root / "knits.log").exists()  # the killed worker's link never finished a job


def test_kill_9_while_the_next_job_is_planned_ahead(tmp_path):
    """first knits, second is planning in the look-ahead thread: both are held, both become
    interrupted, and after retry each is knitted once: first from its kept .dat, second planned
    again from scratch (the killed plan left no mark), so each was planned exactly once."""
    root, first, second = kill_worker_when(
        tmp_path, "planning-ahead",
        lambda q, a, b: q.get(a).state is S.KNITTING and q.get(b).state is S.PLANNING)
    with JobQueue(root) as q:
        link = ScriptedLink(tmp_path / "knits.log")
        summary = make_worker(q, link).run()
        assert sorted(summary.recovered) == [first, second] and summary.done == []
        assert "was knitting" in q.get(first).reason and "was planning" in q.get(second).reason
        assert (root / "plans.log").read_text().split() == ["first"]  # second's plan was killed
        for job_id in (first, second):
            q.retry(job_id)
        q.resume()
        summary = make_worker(q, link).run()
        assert summary.done == [first, second]
    knitted = sorted(filter(None, (tmp_path / "knits.log").read_text().split("\n")))
    assert knitted == [f"knitted job{first:05d}.dat", f"knitted job{second:05d}.dat"]
    assert (root / "plans.log").read_text().split() == ["first", "second"]
