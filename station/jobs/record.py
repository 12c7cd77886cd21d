"""Records that cross module boundaries: a job and one state change.

A job's planning parameters are the planner's own ``planner.pipeline.PlanParams`` (one model);
``params_to_dict``/``params_from_dict`` store them as JSON in the queue.

Times are UTC seconds since the epoch (``float``); the UI formats them. Paths inside a job are
relative to the job folder so a data root can be moved as a whole.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from planner.errors import InputError
from planner.params import PlanParams
from station.jobs.state import JobState


def params_to_dict(params: PlanParams) -> dict:
    """The planner's parameters as JSON-ready data (tuples become lists)."""
    d = asdict(params)
    d["start"], d["end"] = list(params.start), list(params.end)
    return d


def params_from_dict(data: dict) -> PlanParams:
    """Inverse of ``params_to_dict``; an unknown key is an error that names it."""
    known = {f.name for f in fields(PlanParams)}
    unknown = set(data) - known
    if unknown:
        raise InputError(f"plan parameters: unknown key(s) {', '.join(sorted(unknown))} "
                         f"(known: {', '.join(sorted(known))})")
    d = dict(data)
    for key in ("start", "end", "end_vertices"):
        if key in d:
            d[key] = tuple(int(v) for v in d[key])
    d.setdefault("start", (0,))
    return PlanParams(**d)


@dataclass(frozen=True)
class StateChange:
    job_id: int
    at: float
    old: JobState | None  # None for the creation record
    new: JobState
    reason: str
    station: str | None = None  # the station that had the job then (None: none yet, old rows)


@dataclass(frozen=True)
class Job:
    """One queue row. ``artefacts`` maps a role (``program_k``, ``dat``, ``stripes_png``, ...)
    to a file name inside the job folder; ``stats`` holds figures (stitches, courses, seconds)."""

    id: int
    name: str
    folder: str
    mesh: str  # file name of the mesh copy inside the job folder
    params: PlanParams
    profile: str | None  # file name of the profile copy inside the folder, None = default
    state: JobState
    reason: str
    priority: int
    position: int
    copies: int
    copies_done: int
    start_course: int  # knitting (re)starts at this course (0 = from the beginning)
    last_course: int  # last course the machine confirmed
    total_courses: int
    created: float
    updated: float
    artefacts: dict[str, str] = field(default_factory=dict)
    stats: dict[str, float] = field(default_factory=dict)
    station: str | None = None  # the station that has (or last had) the job
    #: where it may run: "station" (a name) and/or "gauge", "needles", "carriers" (a machine
    #: profile's; a station fits with the same gauge and at least the needles and carriers)
    pins: dict[str, str | int] = field(default_factory=dict)
    hashes: dict[str, str] = field(default_factory=dict)  # file name -> SHA-256 (hex)
