"""Errors of the scheduler (knit graph -> knitout)."""

from __future__ import annotations

from planner.errors import InputError, KnitStationError


class ScheduleError(InputError):
    """The knit graph cannot be scheduled on this machine profile (says which row and why)."""


class HelixError(ScheduleError):
    """The knit graph's rows feed each other in a cycle (a helix): no course order exists."""


class FidelityError(KnitStationError):
    """A scheduled program does not make the knit graph's fabric (a scheduler bug)."""
