"""Job life cycle: the states and the one table of allowed transitions.

::

    queued -> planning -> planned -> transferring -> ready -> knitting -> done
                 |           ^            |            |         |  \\-> planned (next copy)
                 v           |            v            v         v
              failed / cancelled / interrupted  (from any stage)
    failed | cancelled | interrupted -> queued (plan again) or planned (artefacts kept)
    planned -> exported -> done   (a ``drive://`` port: the program went to a USB stick and
                                   the operator confirms the knitting with ``queue knitted``)
    interrupted -> transferring / ready / knitting: only a shop station that lost the job by
                   its lease, taking it back at start-up to ask its machine what happened

``planning``, ``transferring``, ``ready`` and ``knitting`` are *held by a worker*: a job found in
one of them when a worker starts was caught mid-stage by a crash and becomes ``interrupted``.
``queued`` and ``planned`` are *runnable*: a worker may take them. ``done``, ``failed`` and
``cancelled`` are terminal until the operator retries (``done`` never is: knit again = copies).
``exported`` waits for the operator: knitted (``done``), exported again (``retry`` ->
``planned``) or cancelled; no worker holds it, so a crash leaves it as it is.
"""

from __future__ import annotations

from enum import StrEnum

from planner.errors import InputError


class JobStateError(InputError):
    """A state change that the life cycle does not allow (names the job, both states)."""


class JobState(StrEnum):
    QUEUED = "queued"
    PLANNING = "planning"
    PLANNED = "planned"
    TRANSFERRING = "transferring"
    READY = "ready"
    KNITTING = "knitting"
    EXPORTED = "exported"  # written to a USB stick; knitted when the operator says so
    DONE = "done"
    FAILED = "failed"
    CANCELLED = "cancelled"
    INTERRUPTED = "interrupted"


S = JobState
_STOPS = {S.FAILED, S.CANCELLED, S.INTERRUPTED}

TRANSITIONS: dict[JobState, frozenset[JobState]] = {
    S.QUEUED: frozenset({S.PLANNING, S.CANCELLED}),
    # a worker stopped cleanly mid-plan gives the job back (planning -> queued)
    S.PLANNING: frozenset({S.PLANNED, S.QUEUED} | _STOPS),
    # planned -> failed: a program that fails the check before it is exported to a stick
    S.PLANNED: frozenset({S.TRANSFERRING, S.EXPORTED, S.FAILED, S.CANCELLED, S.QUEUED}),
    S.TRANSFERRING: frozenset({S.READY, S.PLANNED} | _STOPS),
    S.READY: frozenset({S.KNITTING, S.PLANNED} | _STOPS),
    # knitting -> planned starts the next copy of a job with copies > 1
    S.KNITTING: frozenset({S.DONE, S.PLANNED} | _STOPS),
    S.EXPORTED: frozenset({S.DONE, S.PLANNED, S.QUEUED, S.CANCELLED}),
    S.DONE: frozenset(),
    S.FAILED: frozenset({S.QUEUED, S.PLANNED}),
    S.CANCELLED: frozenset({S.QUEUED, S.PLANNED}),
    # a station that comes back after its lease expired takes the jobs it lost back to the
    # state they had, to ask its machine about them (station.worker, station.reconcile)
    S.INTERRUPTED: frozenset({S.QUEUED, S.PLANNED, S.CANCELLED, S.TRANSFERRING, S.READY,
                              S.KNITTING}),
}

HELD_BY_WORKER = frozenset({S.PLANNING, S.TRANSFERRING, S.READY, S.KNITTING})
RUNNABLE = frozenset({S.QUEUED, S.PLANNED})
TERMINAL = frozenset({S.DONE, S.FAILED, S.CANCELLED})
RETRYABLE = frozenset({S.FAILED, S.CANCELLED, S.INTERRUPTED, S.EXPORTED})  # exported: again
CANCELLABLE = frozenset(s for s, nxt in TRANSITIONS.items() if S.CANCELLED in nxt)


def check_transition(job_id: int, old: JobState, new: JobState) -> None:
    """Raise ``JobStateError`` unless ``old -> new`` is in ``TRANSITIONS``."""
    if new not in TRANSITIONS[old]:
        allowed = ", ".join(sorted(s.value for s in TRANSITIONS[old])) or "none (final)"
        raise JobStateError(f"job {job_id}: cannot go from {old.value} to {new.value} "
                            f"(allowed from {old.value}: {allowed})")
