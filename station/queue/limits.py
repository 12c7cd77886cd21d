"""Ranges of the integers an operator gives the queue (priority, copies, a course, a job id).

SQLite stores signed 64-bit integers, and a value past that raised ``OverflowError`` deep in
the driver (a traceback for ``queue priority 1 9223372036854775808``). Every integer from a
flag, a dialog or a script is checked here first, against a range a shop can use, with a
one-line ``InputError`` (exit 3) that names the value and the range.
"""

from __future__ import annotations

from drivers.session.session import MAX_COURSE
from planner.errors import InputError

PRIORITY = (-1_000_000, 1_000_000)
COPIES = (1, 10_000)
#: A course number goes to the machine as a u32 (``Start.from_course``).
COURSE = (0, MAX_COURSE)
#: The ids SQLite can hold; an id outside them names no job.
JOB_ID = (-(2**63), 2**63 - 1)


def check_range(value: int, what: str, limits: tuple[int, int], hint: str = "") -> int:
    """``value`` if it is an integer within ``limits``; else an ``InputError`` saying so."""
    lo, hi = limits
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(f"{what} = {value!r} must be a whole number {lo}..{hi}")
    if not lo <= value <= hi:
        shown = str(value) if abs(value) < 10**30 else f"{str(value)[:12]}… ({len(str(value))}" \
            " digits)"
        raise InputError(f"{what} = {shown} is outside {lo}..{hi}" + (f"; {hint}" if hint
                                                                          else ""))
    return value


def in_id_range(job_id: int) -> bool:
    """Whether ``job_id`` can name a row at all (outside the range it names no job)."""
    return isinstance(job_id, int) and JOB_ID[0] <= job_id <= JOB_ID[1]
