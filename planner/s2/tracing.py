"""S2's trace of a course integer state (``CourseTracer``): S1 for the few non-face integers,
the fixed-integer solve of σ_c, the knit-graph trace and its check.

The wale levels (``planner.trace.wale_levels``) depend on σ_w only, so they are traced once per
wale state and kept with the σ_w they belong to (a new σ_w array: traced again); what the
tracer needs of the mesh alone (``planner.trace.prepared``) is made once per tracer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.knitgraph.check import CheckReport, check_knitgraph
from planner.mesh.record import Mesh
from planner.s2.form import S2Form
from planner.trace import TraceResult, WaleLevels, trace_knitgraph, wale_levels
from planner.trace.prepared import PreparedMesh, prepare_mesh


@dataclass
class Traced:
    """A course state solved and traced."""

    k: np.ndarray  # course integers (with the non-face ones re-solved by S1)
    sigma: np.ndarray
    objective: float
    residual: float
    trace: TraceResult
    check: CheckReport

    @property
    def helix_ends(self) -> set[int]:
        """The birth and death faces of every helix (empty: helix-free)."""
        return {f for h in self.check.helices for f in h.birth_faces + h.death_faces}


class CourseTracer:
    """Traces course states against one wale form (module docstring)."""

    def __init__(self, mesh: Mesh, course: S2Form, period_w: float, time: np.ndarray):
        self.mesh, self.course, self.period_w, self.time = mesh, course, period_w, time
        self._levels: tuple[np.ndarray, WaleLevels] | None = None  # (σ_w, its wale levels)
        self._prepared: PreparedMesh | None = None  # made at the first trace

    def __call__(self, kc: np.ndarray, sigma_w: np.ndarray) -> Traced:
        kc = self.course.optimise_rest(self.mesh, kc)
        sigma_c, obj_c, res_c = self.course.solve(kc)
        if self._prepared is None:
            self._prepared = prepare_mesh(self.mesh, self.time)
        if self._levels is None or self._levels[0] is not sigma_w:
            self._levels = (sigma_w, wale_levels(self.mesh, sigma_w, self.period_w, self.time,
                                                 self._prepared))
        tr = trace_knitgraph(self.mesh, sigma_c, sigma_w, self.course.P, self.period_w,
                             time=self.time, wale=self._levels[1], prepared=self._prepared)
        return Traced(kc, sigma_c, obj_c, res_c, tr, check_knitgraph(tr.graph, tr.row_ends))
