"""Records S2 returns (``planner.s2.strategy.plan_s2``): the result, its per-iteration log and
its error."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.constraints import EqualitySystem
from planner.errors import KnitStationError
from planner.knitgraph.check import CheckReport
from planner.s2.bands import BandLog
from planner.s2.cycles import HelixCycle
from planner.s2.refine import RefineLog
from planner.s2.restore import RestoreLog
from planner.trace import TraceResult


class S2Error(KnitStationError):
    """S2 cannot run on this input (says what is missing)."""

    exit_code = 3


@dataclass
class IterationLog:
    """One trace of the helix loop (or of a restore try): counts, energy, what was done."""

    iteration: int
    helices: int
    course_singular: int
    wale_singular: int
    nodes: int
    objective: float
    seconds: float
    actions: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class S2Result:
    sigma_c: np.ndarray
    sigma_w: np.ndarray
    k_c: np.ndarray  # (F,) course stripe indices
    k_w: np.ndarray  # (F,) wale stripe indices
    trace: TraceResult
    check: CheckReport
    log: list[IterationLog]
    cycles: list[HelixCycle]
    objective_c: float
    objective_w: float
    lower_bound_c: float
    lower_bound_w: float
    n_integers: int
    helices_before: int
    helices_after: int
    seconds: float
    max_residual: float
    course_system: EqualitySystem
    wale_system: EqualitySystem
    wale_refine: RefineLog | None = None  # the local refinement of the wale indices
    bands: BandLog | None = None  # the proactive band balancing (``bands``), None if off
    restore: RestoreLog | None = None  # re-insertion of cancelled pairs (``restore``)

    @property
    def objective(self) -> float:
        return self.objective_c + self.objective_w

    @property
    def lower_bound(self) -> float:
        return self.lower_bound_c + self.lower_bound_w
