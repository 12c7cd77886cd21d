"""Errors of the queue that are not about one job's state: the database cannot be reached, a
station name is taken, a job file changed under the queue."""

from __future__ import annotations

from planner.errors import InputError, KnitStationError
from station import exit_codes


class QueueUnreachable(KnitStationError):
    """The queue database cannot be reached (server down, refused, wrong credentials)."""

    exit_code = exit_codes.MACHINE


class StationLiveError(InputError):
    """A worker asked for a station name that another live worker holds."""


class JobFileChanged(InputError):
    """A job file's content no longer matches the hash the queue recorded for it."""
