"""What the worker does with a planned job when its machine is a stick (``DrivePort``).

``planned -> exported`` when the program is on the stick. A stick problem (missing, not
mounted, read-only, full, pulled mid-write, a name clash, an unreadable manifest) pauses the
queue with the reason and leaves the job ``planned``: nothing is lost, and after the operator
fixes the stick and resumes, the same job is exported. A program that fails the check is the
job's problem, not the stick's: the job fails (the queue goes on with the next one).
"""

from __future__ import annotations

from collections.abc import Callable

from planner.errors import KnitStationError
from station.jobs import Job, JobState, JobStateError
from station.queue import JobQueue
from station.stick.jobs import NotPlannedError
from station.stick.port import DrivePort
from station.stick.verify import ProgramCheckError

S = JobState


def export_planned(queue: JobQueue, port: DrivePort, job: Job,
                   set_status: Callable[..., None]) -> JobState:
    """Export ``job`` (planned) to ``port``'s stick; the job's state afterwards."""
    set_status(stage="exporting", job=job, sent=0, size=0, force=True)

    def progress(stage: str, fraction: float | None, message: str) -> None:
        set_status(stage="exporting", job=job, fraction=fraction, message=message)

    try:
        record = port.export(queue, job.id, progress=progress, expect=S.PLANNED)
    except JobStateError:
        raise  # cancelled meanwhile: the worker leaves it alone
    except (ProgramCheckError, NotPlannedError) as exc:
        queue.transition(job.id, S.FAILED, str(exc), expect=S.PLANNED)
        queue.log("stick", f"job {job.id} {job.name}: {exc}", level="error", job_id=job.id)
        return S.FAILED
    except KnitStationError as exc:
        queue.pause(f"job {job.id} {job.name}: not exported: {exc}; then resume the queue")
        queue.log("stick", f"job {job.id} {job.name}: not exported, queue paused: {exc}",
                  level="warning", job_id=job.id)
        set_status(stage="paused", job=job, force=True)
        return S.PLANNED
    set_status(stage="exported", job=job, file=str(record.path), force=True)
    return S.EXPORTED
