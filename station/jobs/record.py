"""Records that cross module boundaries: a job, one state change, the planning parameters.

Times are UTC seconds since the epoch (``float``); the UI formats them. Paths inside a job are
relative to the job folder so a data root can be moved as a whole.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from planner.errors import InputError
from station.jobs.state import JobState


@dataclass(frozen=True)
class PlanParams:
    """What the planner needs besides the mesh (``knit-station plan`` flags, as data).

    ``start``/``end`` are boundary-loop ids of the mesh (``knit-station mesh`` lists them);
    ``end_vertex`` replaces ``end`` for a cap. ``course_height``/``wale_width`` in millimetres.
    """

    start: tuple[int, ...] = (0,)
    end: tuple[int, ...] = ()
    end_vertex: int | None = None
    course_height: float = 4.0
    wale_width: float = 4.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not self.start:
            raise InputError("plan parameters: start needs at least one boundary loop id")
        if self.end and self.end_vertex is not None:
            raise InputError("plan parameters: give end loops or end_vertex, not both")
        for key in ("course_height", "wale_width", "scale"):
            value = getattr(self, key)
            if not value > 0:
                raise InputError(f"plan parameters: {key} = {value} must be > 0")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["start"], d["end"] = list(self.start), list(self.end)
        return d

    @classmethod
    def from_dict(cls, data: dict) -> PlanParams:
        known = {"start", "end", "end_vertex", "course_height", "wale_width", "scale"}
        unknown = set(data) - known
        if unknown:
            raise InputError(f"plan parameters: unknown key(s) {', '.join(sorted(unknown))} "
                             f"(known: {', '.join(sorted(known))})")
        d = dict(data)
        for key in ("start", "end"):
            if key in d:
                d[key] = tuple(int(v) for v in d[key])
        return cls(**d)


@dataclass(frozen=True)
class StateChange:
    job_id: int
    at: float
    old: JobState | None  # None for the creation record
    new: JobState
    reason: str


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
