"""An idle worker learns of a new job by the queue's push (``JobQueue.watch``: LISTEN/NOTIFY
on PostgreSQL, the change counter on SQLite), not by re-reading the queue: with the re-read
safety net set to a minute, a job added from another connection still starts at once. On
both engines."""

from __future__ import annotations

import threading
import time

from test_worker_flow import ScriptedLink, recorded_plan

from station.jobs import JobState
from station.queue import JobQueue
from station.stages import InlinePlanRunner
from station.worker import Worker, WorkerOptions, default_station


def test_an_idle_worker_is_woken_by_a_new_job(tmp_path, queue_url, mesh):
    root = tmp_path / "data"
    url = queue_url
    with JobQueue(root, url=url) as q:
        link = ScriptedLink(tmp_path / "machine.log")
        worker = Worker(q, plan=recorded_plan, connect=lambda: link, runner=InlinePlanRunner(),
                        options=WorkerOptions(poll_seconds=60, rescan_seconds=60),
                        station=default_station("pushed"))
        thread = threading.Thread(target=worker.run, daemon=True)
        thread.start()
        try:
            deadline = time.monotonic() + 20
            while not any(r.name == "pushed" and r.state == "idle" for r in q.stations()):
                assert time.monotonic() < deadline, "the worker never went idle"
                time.sleep(0.05)
            time.sleep(0.5)  # idle, waiting on the watch
            with JobQueue(root, url=url) as other:
                job = other.add(mesh, name="late")
            t0 = time.monotonic()
            while q.get(job.id).state is not JobState.DONE:
                assert time.monotonic() - t0 < 10, "not woken: the worker waited for a re-read"
                time.sleep(0.02)
            assert q.get(job.id).station == "pushed"
        finally:
            worker.request_stop("test over")
            thread.join(30)
        assert not thread.is_alive()
