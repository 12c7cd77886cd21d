"""What a row relaxation is asked for (``RelaxParams``), checked once, and the error it raises
(``RelaxError``); the defaults' reasons are in ``planner.trace.relax``'s module docstring.

Units: ``period_c`` and ``period_w`` in model units; ``min_gap``, ``end_margin``,
``max_slide`` and ``nudges`` in units of ``period_w`` (P_w); weights are dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import KnitStationError

WALE_WEIGHTS = (0.03, 0.1, 0.3, 1.0, 3.0)  # one relaxation each (relax module docstring)
# node-stage candidates: the row-stage arc moved by these (P_w; relax module docstring)
NUDGES = (-0.25, -0.2, -0.15, -0.1, -0.05, 0.05, 0.1, 0.15, 0.2, 0.25)
NUDGE_ROUNDS = 2  # node stages, each with the nudges of the state the last one left
MAX_PASSES = 100  # acceptance passes (a safeguard: every move raises a bounded total)


class RelaxError(KnitStationError):
    """The trace cannot be relaxed (bad parameters, or its course polylines do not match its
    nodes)."""


@dataclass(frozen=True)
class RelaxParams:
    """The parameters of ``relax_rows``, checked on construction (``RelaxError`` names the
    first bad one and what it must be)."""

    period_c: float  # target of a wale edge (model units)
    period_w: float  # target of a course edge, and the unit of every arc below
    course_weight: float = 1.0  # weight of the even-spacing rows
    wale_weights: tuple[float, ...] = WALE_WEIGHTS  # one relaxation per weight
    anchor_weight: float = 0.05  # weight of s − s⁰ = 0
    iterations: int = 3  # re-linearisations of the wale term
    min_gap: float = 0.05  # P_w: a row gap never closes below min(traced gap, this)
    end_margin: float = 0.01  # P_w: an open row's end nodes stay this far inside its ends
    steps: int = 4  # candidates s⁰ + t (s − s⁰), t = 1/steps … 1, per relaxation
    accept: bool = True  # False: the first relaxation as it is (for comparison)
    nodes: bool = True  # False: stop after the row stage
    max_slide: float = 1.0  # P_w: no candidate slides further (inf: no cap)
    nudges: tuple[float, ...] = NUDGES  # P_w: the node stage's extra moves (() for none)

    def __post_init__(self) -> None:
        for name in ("period_c", "period_w", "course_weight", "anchor_weight", "min_gap"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise RelaxError(f"relax: {name} = {v!r} must be a positive number")
        if not self.max_slide > 0:  # NaN fails too; inf means no cap
            raise RelaxError(f"relax: max_slide = {self.max_slide!r} must be a positive "
                             "number of P_w (inf for no cap)")
        if not (np.isfinite(self.end_margin) and self.end_margin >= 0):
            raise RelaxError(f"relax: end_margin = {self.end_margin!r} must be a number ≥ 0")
        ww = tuple(self.wale_weights)
        if not ww or not all(np.isfinite(w) and w >= 0 for w in ww):
            raise RelaxError(f"relax: wale_weights = {self.wale_weights!r} must be one or "
                             "more numbers ≥ 0")
        for name in ("iterations", "steps"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise RelaxError(f"relax: {name} = {v!r} must be a whole number ≥ 1")
        # tuples from here on (a list or generator given by the caller is read once)
        object.__setattr__(self, "wale_weights", ww)
        object.__setattr__(self, "nudges", tuple(self.nudges))
