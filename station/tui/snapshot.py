"""What the UI shows, read in one go from the queue database (no Textual here).

The worker publishes its status (stage, job, course, ETA, link snapshot) into the database;
``read_snapshot`` joins that with the job list and the queue state. A status older than
``STALE_SECONDS`` while no worker holds the lock is shown as "no worker".
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from station.jobs import Job
from station.queue import JobQueue
from station.worker import data_root_lock_holder

STALE_SECONDS = 5.0


@dataclass(frozen=True)
class Snapshot:
    jobs: tuple[Job, ...] = ()
    paused: bool = False
    pause_reason: str = ""
    worker_pid: int | None = None  # pid holding the worker lock, None if no worker runs
    status: dict = field(default_factory=dict)  # the worker's last published status
    # left out of equality: it grows on every read, and a snapshot that differs only in it
    # must not redraw the screens
    status_age: float | None = field(default=None, compare=False)
    jobs_mark: tuple = ()  # JobQueue.jobs_mark() of ``jobs``

    def job(self, job_id: int | None) -> Job | None:
        return next((j for j in self.jobs if j.id == job_id), None)

    @property
    def link(self) -> dict:
        return self.status.get("link") or {} if self.worker_pid is not None else {}

    @property
    def current_job(self) -> Job | None:
        if self.worker_pid is None:
            return None
        info = self.status.get("job")
        return self.job(info["id"]) if info else None


def read_snapshot(queue: JobQueue, *, clock=time.time, previous: Snapshot | None = None
                  ) -> Snapshot:
    """The UI's view of the queue; the job list is read again only if its mark moved since
    ``previous`` (while a job knits the worker's status changes several times a second, the
    job list far less often)."""
    published = queue.machine_status()
    status, age = ({}, None) if published is None else (published[1], clock() - published[0])
    mark = queue.jobs_mark()
    jobs = previous.jobs if previous is not None and previous.jobs_mark == mark else \
        tuple(queue.jobs())
    return Snapshot(jobs=jobs, paused=queue.paused, pause_reason=queue.pause_reason,
                    worker_pid=data_root_lock_holder(queue.data_root), status=status,
                    status_age=age, jobs_mark=mark)
