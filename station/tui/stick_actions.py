"""The UI's stick actions, kept out of the screens: where the stick is, export a job in a
thread (a big program takes seconds to check and write; the UI keeps drawing), and the text of
a job's last export for the job detail."""

from __future__ import annotations

from pathlib import Path

from station.config import StationConfig
from station.jobs import Job, JobState
from station.queue import JobQueue
from station.stick.jobs import export_job, last_export
from station.stick.port import is_drive_port, parse_drive_port
from station.stick.status import StickStatus, stick_status

DEFAULT_FOLDER = Path("/media/usb")
EXPORTABLE = frozenset(JobState) - {JobState.QUEUED, JobState.PLANNING}


def stick_folder(config: StationConfig) -> tuple[Path, bool] | None:
    """(folder, require a mount) of the configured stick port, None if the machine is not one."""
    if not is_drive_port(config.machine_port):
        return None
    return parse_drive_port(config.machine_port)


def configured_stick_status(config: StationConfig) -> StickStatus | None:
    where = stick_folder(config)
    return None if where is None else stick_status(where[0], require_mount=where[1])


def can_export(job: Job | None) -> bool:
    return job is not None and job.state in EXPORTABLE and bool(job.artefacts.get("dat"))


def export_in_thread(config: StationConfig, job_id: int, folder: Path,
                     require_mount: bool) -> str:
    """Runs in a Textual thread worker: its own connection to the configured queue (SQLite or
    the shop's PostgreSQL); returns the message."""
    from station.queue import open_queue

    with open_queue(config) as q:
        record = export_job(q, job_id, folder, require_mount=require_mount)
    e = record.entry
    return f"job {job_id}: {record.path} written ({e.size} bytes, sha256 {e.sha256[:12]}); " \
           "the stick can be pulled"


def export_detail(queue: JobQueue, job: Job | None) -> str:
    """Where and when the job was last exported, for the job detail line ("" if never)."""
    if job is None:
        return ""
    last = last_export(queue.history(job.id))
    if last is None:
        return ""
    return f"job {job.id} {job.name}: {last.reason}"
