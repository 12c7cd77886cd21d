"""What a plan takes besides the mesh and the output folder: ``PlanParams`` and its choices.

A module of its own, free of NumPy and SciPy, because the records that cross into ``station``
(job records, the queue store, the CLI's parsers) need it and must stay quick to import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.errors import InputError

STRATEGIES = ("s1", "s2")
MACHINE_COURSES_PER_ROW = 2  # the scheduler knits each knit-graph node twice (two loops)
PAIR_SOURCES = ("s2", "knoppel")  # where --auto-pair takes its singular triangles from
# the time function (planner.timefunction): the paper's harmonic one, or a geodesic distance;
# "auto": harmonic, and where its stitches are uneven (a share of course or wale edges within
# 10 % of the target below AUTO_TIME_SHARE) distance too, keeping the more even plan
TIME_FUNCTIONS = ("harmonic", "distance", "auto")
AUTO_TIME_SHARE = 0.9
# auto by default: even stitches on every mesh (issue 11); it costs a second solve only where
# the harmonic plan is uneven (the bunny); elsewhere only the edge statistics, since the trace
# and relaxation it measures are the ones the plan writes
DEFAULT_TIME = "auto"


@dataclass(frozen=True)
class PlanParams:
    """What ``knit-station plan`` takes besides the mesh and the output folder.

    ``course_height`` is the course period ``P_c``: the spacing of knit-graph rows, not of
    machine courses. The scheduler knits every node as ``MACHINE_COURSES_PER_ROW`` = 2 machine
    courses, so a machine course is ``P_c / 2`` tall (for 2 mm courses pass 4 mm).
    ``wale_width`` is the wale period ``P_w``, one needle's column. ``auto_pair`` (S1 only)
    takes singular faces from ``pair_source`` and joins them automatically
    (``planner.s2.autopair``) instead of using the constraints file's alone. ``relax`` writes
    the relaxed embedding (``planner.trace.relax``: nodes slid along their course rows so
    stitches are evenly spaced, kept where that does not lower the share of edges within
    10 %; topology unchanged) instead of the raw level-set positions. ``s1_deadline`` bounds
    each form's S1 integer search; past it the best point found is used and the report says
    it is not proven optimal, with the proven lower bound and the gap."""

    start: tuple[int, ...]
    end: tuple[int, ...] = ()
    end_vertex: int | None = None
    end_vertices: tuple[int, ...] = ()  # several end vertices (a glove's fingertips)
    end_tips: bool = False  # end at every protrusion tip, found by planner.ends
    course_height: float = 4.0  # mm, = P_c
    wale_width: float = 4.0  # mm, = P_w
    constraints: str | None = None  # TOML constraints file
    scale: float = 1.0  # mesh units → mm
    strategy: str = "s1"
    auto_pair: bool = False  # S1 only: singular faces from pair_source, paired automatically
    pair_source: str = "s2"  # "s2" (helix-free S2 first) or "knoppel" (its start only)
    profile: str | None = None  # machine profile TOML for scheduling (None: the default)
    render: bool = True  # write stripes.png / knitgraph.png
    knit: bool = True  # run trace, check and schedule when they exist
    relax: bool = True  # slide nodes along their rows for even spacing (planner.trace.relax)
    verify: bool = True  # virtual-bed check, fidelity proof, peer check (--no-verify skips)
    time: str = DEFAULT_TIME  # harmonic, distance or auto (planner.timefunction)
    s1_deadline: float = 10.0  # seconds of S1 integer search per form, then "not proven"

    def __post_init__(self) -> None:
        d = self.s1_deadline
        if isinstance(d, bool) or not (isinstance(d, int | float) and math.isfinite(d)
                                       and d > 0):
            raise InputError(f"plan: s1-deadline = {d!r} must be a positive number of seconds "
                             "(the S1 integer search stops there with its best point, marked "
                             "not proven optimal)")
        for key in ("course_height", "wale_width", "scale"):
            v = getattr(self, key)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InputError(f"plan: {key.replace('_', '-')} = {v!r} must be a positive "
                                 "number (millimetres)" if key != "scale" else
                                 f"plan: scale = {v!r} must be a positive number")
        if self.strategy not in STRATEGIES:
            raise InputError(f"plan: unknown strategy {self.strategy!r} (use "
                             f"{' or '.join(STRATEGIES)})")
        if self.auto_pair and self.strategy != "s1":
            raise InputError("plan: --auto-pair pairs singular faces for S1; use it with "
                             "--strategy s1 (S2 places them itself)")
        ends = [name for name, given in (("--end", bool(self.end)),
                                         ("--end-vertex", self.end_vertex is not None
                                          or bool(self.end_vertices)),
                                         ("--end-tips", self.end_tips)) if given]
        if len(ends) > 1:
            raise InputError(f"plan: give one way to end the knit, not {' and '.join(ends)}")
        if self.end_vertex is not None and self.end_vertices:
            raise InputError("plan: give end vertices as end_vertex (one) or end_vertices "
                             "(several), not both")
        if self.pair_source not in PAIR_SOURCES:
            raise InputError(f"plan: unknown pair source {self.pair_source!r} (use "
                             f"{' or '.join(PAIR_SOURCES)})")
        if self.time not in TIME_FUNCTIONS:
            raise InputError(f"plan: unknown time function {self.time!r} (use --time "
                             f"{' or '.join(TIME_FUNCTIONS)})")


FINISHES = ("bind-off", "waste")  # how the scheduler ends a knit (planner.schedule.finish)
