"""What the operator must hear about, found by comparing two snapshots (no Textual here): a job
that finished, a job that failed (a machine fault or a planning failure). The UI rings the
terminal bell and raises a banner for each; ``[ui] notify_command`` in the station config runs
an external command too (a horn, a lamp, a message to a phone), with the event in its
environment: ``KNIT_STATION_EVENT`` (done | fault | failed), ``KNIT_STATION_JOB_ID``,
``KNIT_STATION_JOB_NAME``, ``KNIT_STATION_MESSAGE``.
"""

from __future__ import annotations

import os
import shlex
import subprocess
from dataclasses import dataclass

from planner.errors import InputError
from station.jobs import JobState
from station.tui.snapshot import Snapshot

S = JobState


@dataclass(frozen=True)
class StationEvent:
    kind: str  # "done" | "fault" (the machine stopped) | "failed" (planning or transfer)
    job_id: int
    job_name: str
    message: str

    @property
    def headline(self) -> str:
        what = {"done": "DONE", "fault": "MACHINE FAULT", "failed": "FAILED"}[self.kind]
        return f"{what}: job {self.job_id} {self.job_name}"


def events_between(old: Snapshot, new: Snapshot) -> list[StationEvent]:
    """Jobs that became done or failed between ``old`` and ``new`` (in job order)."""
    before = {j.id: j.state for j in old.jobs}
    out = []
    for job in new.jobs:
        was = before.get(job.id)
        if was is None or was is job.state:
            continue
        if job.state is S.DONE:
            out.append(StationEvent("done", job.id, job.name, job.reason))
        elif job.state is S.FAILED:
            kind = "fault" if "machine fault" in job.reason else "failed"
            out.append(StationEvent(kind, job.id, job.name, job.reason))
    return out


def run_hook(command: str, event: StationEvent) -> subprocess.Popen | None:
    """Start ``command`` (split like a shell would, not run by one) for ``event``; it runs on
    its own, its output discarded, and the UI does not wait for it."""
    if not command.strip():
        return None
    env = dict(os.environ, KNIT_STATION_EVENT=event.kind, KNIT_STATION_JOB_ID=str(event.job_id),
               KNIT_STATION_JOB_NAME=event.job_name, KNIT_STATION_MESSAGE=event.message)
    try:
        return subprocess.Popen(shlex.split(command), env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
    except (OSError, ValueError) as exc:
        raise InputError(f"ui.notify_command {command!r}: cannot run it: {exc}; fix it in "
                         "the station config") from None
