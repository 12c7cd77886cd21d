"""A queue job and the stick: export its program (``planned -> exported``), and the operator's
confirmation that it was knitted (``exported -> done``).

The CLI (``knit-station export JOB``), the worker on a ``drive://`` port and the UI's *Export
to stick* all go through ``export_job``, so they name, check and record a job the same way.
Where and when a job was exported is the reason of its ``exported`` state change
(``export_reason``), so ``queue show`` and the UI's job detail read it from the history.
"""

from __future__ import annotations

import socket
import time
from pathlib import Path

from planner.errors import InputError
from planner.profile import load_profile
from planner.progress import Progress, no_progress
from station.jobs import Job, JobState, StateChange
from station.queue import JobQueue
from station.stick.export import ExportRecord, Writer, export_program, write_to_drive
from station.stick.names import check_stick_name, job_stick_name

S = JobState


class NotPlannedError(InputError):
    """The job has no program yet (exit 3, nothing written)."""


def station_id(queue: JobQueue) -> str:
    """Who wrote a stick entry: this host and data root (job ids are per data root)."""
    return f"{socket.gethostname()}:{queue.data_root}"


def job_program(queue: JobQueue, job: Job) -> Path:
    """The job's ``.dat``, or ``NotPlannedError`` saying what to wait for."""
    dat = job.artefacts.get("dat")
    path = queue.folder(job) / dat if dat else None
    if job.state in (S.QUEUED, S.PLANNING) or path is None or not path.is_file():
        raise NotPlannedError(f"job {job.id} {job.name} is {job.state.value} and has no planned "
                              ".dat yet; let the worker plan it (knit-station worker), then "
                              "export it")
    return path


def export_reason(record: ExportRecord) -> str:
    e = record.entry
    return (f"exported as {e.name} to {record.path.parent} at {e.written} ({e.size} bytes, "
            f"sha256 {e.sha256[:12]}, {e.courses} courses)")


def export_job(queue: JobQueue, job_id: int, folder: Path, *, name: str | None = None,
               replace: bool = False, require_mount: bool = True,
               writer: Writer = write_to_drive, progress: Progress = no_progress,
               expect: JobState | None = None) -> ExportRecord:
    """Export job ``job_id``'s program to ``folder``; a planned job becomes ``exported`` (an
    exported one keeps its state with the new reason; others only get a log line).
    ``expect``: the state the caller saw (the worker's compare-and-set)."""
    job = queue.get(job_id)
    path = job_program(queue, job)
    stick_name = check_stick_name(name) if name else job_stick_name(job.id, job.name)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read job {job.id}'s program: {exc.strerror}") from None
    profile = load_profile(queue.folder(job) / job.profile if job.profile else None)
    record = export_program(data, Path(folder), stick_name, profile=profile,
                            source=f"job {job.id} {path.name}", job=job.id, job_name=job.name,
                            station=station_id(queue), replace=replace,
                            require_mount=require_mount, writer=writer, progress=progress)
    why = export_reason(record)
    now = queue.get(job.id)
    if now.state is S.PLANNED:
        queue.transition(job.id, S.EXPORTED, why, expect=expect or S.PLANNED,
                         stats=dict(now.stats) | {"exported_at": time.time()})
    elif now.state is S.EXPORTED:
        queue.update(job.id, expect=S.EXPORTED, reason=why)
    queue.log("stick", f"job {job.id} {job.name}: {why}", job_id=job.id)
    return record


def last_export(history: list[StateChange]) -> StateChange | None:
    """The job's latest ``exported`` state change (where and when), or None."""
    return next((h for h in reversed(history) if h.new is S.EXPORTED), None)


def mark_knitted(queue: JobQueue, job_id: int, note: str = "") -> Job:
    """The operator knitted an exported job from the stick: ``done`` (all its copies)."""
    job = queue.get(job_id)
    if job.state is not S.EXPORTED:
        raise InputError(f"job {job.id} {job.name} is {job.state.value}, not exported; only a "
                         "job exported to a stick is marked knitted by hand")
    why = "knitted from the stick, confirmed by the operator" + (f": {note}" if note else "")
    done = queue.transition(job.id, S.DONE, why, expect=S.EXPORTED, copies_done=job.copies)
    queue.log("stick", f"job {job.id} {job.name}: {why}", job_id=job.id)
    return done
