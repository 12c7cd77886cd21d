"""Errors for constraint input: each message names the constraint entry it comes from."""

from __future__ import annotations

from planner.errors import InputError


class ConstraintError(InputError):
    """A constraint entry cannot be used as given (unknown face/vertex/loop, a path through a
    singular face, a missing or malformed field). The message starts with the entry's label."""


class ConstraintConflictError(ConstraintError):
    """The compiled equality system has no solution: some constraints contradict each other.
    ``labels`` are the rows that carry the contradiction (largest residual first)."""

    def __init__(self, message: str, labels: tuple[str, ...] = ()):
        super().__init__(message)
        self.labels = labels
