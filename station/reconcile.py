"""What a restarted worker does with a job a dead worker left on the machine: ask the machine.

A worker killed while a job was ``transferring``, ``ready`` or ``knitting`` cannot know from its
own records what the machine did since: it may have finished the job, still be knitting it,
have stopped at a fault, or never have started it. ``decide`` compares the job with the
machine's own report (the file name and content hash it holds, its state and course) and
returns a ``Verdict``; the worker applies it. The rules, in order:

* the machine cannot be asked → ``interrupted`` with "machine state unknown" (no course is
  suggested: only the machine could say one);
* the machine runs (knitting or paused) this job's program → ``follow`` it from there;
* the job was knitting (its start was acknowledged) and the machine *finished* this program →
  ``done`` with the machine's course count;
* the job was knitting and the machine stopped at a fault in this program at course N →
  ``interrupted at course N`` as the machine reports it;
* the job was only being sent (``transferring``, or ``ready`` before its start) and the machine
  is not knitting it → ``resend``: nothing was knitted, the upload resumes and is idempotent;
* anything else for a knitting job (the machine holds another program, or holds this one but
  knits nothing) → ``interrupted`` with the machine's state, and no course.

A ``ready`` job whose program the machine finished was started by the dead worker (the worker
records ``knitting`` only after the machine acknowledged the start, and a new transfer of a
later copy leaves the machine ``ready`` again), so that is ``done`` too.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from drivers.session.records import MachineStatus
from station.jobs import Job, JobState

S = JobState
#: States in which a job may be on the machine: the ones the machine is asked about.
ON_MACHINE = frozenset({S.TRANSFERRING, S.READY, S.KNITTING})
RUNNING = frozenset({"knitting", "paused"})


@dataclass(frozen=True)
class Verdict:
    action: str  # "follow", "done", "interrupted", "resend"
    reason: str  # for the job history
    course: int | None = None  # the machine's completed course (None: the machine said none)
    courses: int = 0  # the machine's course count of the program


def program_name(job: Job) -> str:
    """The name a job's program has in machine memory."""
    return f"job{job.id:05d}.dat"


def program_digest(path: Path) -> str:
    """SHA-256 (hex) of the job's program file, as the machine reports it for what it holds."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def decide(job: Job, machine: MachineStatus | None, digest: str, *,
           unreachable: str = "") -> Verdict:
    """The verdict for ``job`` (in ``ON_MACHINE``) given the machine's report (None: no report,
    ``unreachable`` says why)."""
    was = f"was {job.state.value}"
    if machine is None:
        return Verdict("interrupted", f"worker restarted after a crash ({was}); machine state "
                       f"unknown: {unreachable or 'no report'}; check the fabric on the machine "
                       "before a retry")
    ours = machine.file == program_name(job) and machine.sha256 == digest
    where = (f"course {machine.course} of {machine.courses}" if machine.courses else
             "no course")
    if ours and machine.state in RUNNING:
        return Verdict("follow", f"worker restarted after a crash ({was}): the machine is "
                       f"{machine.state} {machine.file} at {where}; following it",
                       machine.course, machine.courses)
    started = job.state in (S.KNITTING, S.READY)
    if ours and started and machine.state == "finished":
        return Verdict("done", f"worker restarted after a crash ({was}): the machine "
                       f"finished {machine.file} ({machine.courses} courses)",
                       machine.course, machine.courses)
    if ours and started and machine.state == "fault":
        stop = machine.fault_course or machine.course + 1
        return Verdict("interrupted", f"interrupted at course {stop} as the machine reports "
                       f"({was}): {machine.fault_reason or 'fault ' + hex(machine.fault_code)}"
                       f"; fix it, then retry --from-course {stop}",
                       machine.course, machine.courses)
    if job.state is not S.KNITTING:
        return Verdict("resend", f"worker restarted after a crash ({was}): the machine is "
                       f"{machine.state} and is not knitting this job; sending it again")
    holds = (f"holds {machine.file}" + ("" if ours else " (another program)")
             if machine.file else "holds no program")
    return Verdict("interrupted", f"worker restarted after a crash ({was}); the machine is "
                   f"{machine.state} and {holds}: machine state unknown for this job; check "
                   "the fabric before a retry")
