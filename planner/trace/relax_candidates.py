"""The candidate arcs the acceptance of ``planner.trace.relax`` chooses from, per node, and
their 3-D points (conventions in that module's docstring).

Candidate 0 is always the traced state; a node's choice is an index into the candidates.
Arcs are in P_w and unwrapped (a closed row's arc may leave [0, L]; points read them mod L).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.trace.relax_layout import RowLayout
from planner.trace.relax_polylines import CoursePolylines


@dataclass(frozen=True)
class Candidates:
    """Every node's candidate arcs and their points, candidate by candidate."""

    arcs: np.ndarray  # (C, n) P_w, unwrapped; row 0 the traced arcs
    points: np.ndarray  # (C, n, 3) model units; row 0 exactly the traced positions


@dataclass(frozen=True)
class Acceptance:
    """The candidate every node ended on after an acceptance stage."""

    choice: np.ndarray  # (n,) index into the candidates (0: traced)
    moved: int  # rows (row stage) or nodes (node stage) that left their starting candidate
    passes: int  # passes over all rows or node colours; the last moved none (or MAX_PASSES)


def candidates(curves: CoursePolylines, layout: RowLayout, solutions: list[np.ndarray],
               traced: np.ndarray, period_w: float, steps: int, max_slide: float
               ) -> Candidates:
    """Candidate 0 the traced arcs (points exactly ``traced``: re-read ones differ by
    rounding), then s⁰ + t (s − s⁰) for every relaxation s in ``solutions`` (its displacement
    scaled down per row so that no node of the row slides over ``max_slide`` P_w) and
    t = 1/steps, …, 1."""
    s0 = layout.s0
    ts = np.arange(1, steps + 1) / steps
    capped = []
    for s in solutions:
        d = s - s0
        for r in layout.rows:
            big = np.abs(d[r]).max()
            if big > max_slide:
                d[r] *= max_slide / big
        capped.append(s0 + d)
    x = np.stack([s0] + [s0 + t * (s - s0) for s in capped for t in ts])
    pos = _points(curves, layout, x, period_w)
    pos[0] = traced
    return Candidates(x, pos)


def nudged(curves: CoursePolylines, layout: RowLayout, cands: Candidates, choice: np.ndarray,
           period_w: float, max_slide: float, nudges: tuple[float, ...]) -> Candidates:
    """``cands`` with ``nudges`` added for the node stage: every node's current arc (its
    ``choice``) moved by each nudge (P_w; a nudge past ``max_slide`` from the traced arc stays
    put)."""
    if not nudges:
        return cands
    s0 = layout.s0
    base = cands.arcs[choice, np.arange(len(s0))]
    xn = np.stack([base + d for d in nudges])
    xn = np.where(np.abs(xn - s0) <= max_slide, xn, base)
    return Candidates(np.concatenate([cands.arcs, xn]),
                      np.concatenate([cands.points, _points(curves, layout, xn, period_w)]))


def _points(curves: CoursePolylines, layout: RowLayout, x: np.ndarray, P: float) -> np.ndarray:
    """(C, n, 3) points of the (C, n) arcs ``x`` (P_w), every candidate read at once."""
    C, n = x.shape
    line = np.tile(layout.line, C)
    return curves.points(line, layout.wrap_on(line, x.ravel()) * P).reshape(C, n, 3)
