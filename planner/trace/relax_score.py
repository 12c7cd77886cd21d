"""The quantity the acceptance of ``planner.trace.relax`` keeps (conventions in its module
docstring): Q = (edges within 10 % of their target, − Σ (length / target − 1)²), compared
lexicographically; course edges measured along their row, wale edges by 3-D chords.

A relative error is ``length / target − 1`` (dimensionless). Course edges along one polyline
have length ``|x_b − x_a + wrap|`` in P_w (arcs x, ``wrap`` the row's length on a closed row's
closing edge, else 0); the rest are scored by chords.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.knitgraph.graph import KnitGraph
from planner.knitgraph.stats import TOLERANCE
from planner.trace.relax_layout import RowLayout
from planner.trace.tolerances import SCORE_TIE


@dataclass(frozen=True)
class ScoredEdges:
    """The edges the acceptance scores: course edges (``course_edges()`` order), then wale
    edges (``wale_edges()`` order)."""

    ends: np.ndarray  # (E, 2) node ids
    target: np.ndarray  # (E,) target length, model units (P_w course, P_c wale)
    on_row: np.ndarray  # (E,) bool: a course edge along one polyline, scored by arcs
    wrap: np.ndarray  # (E,) P_w added to its arc difference (a closed row's closing edge)


def scored_edges(g: KnitGraph, layout: RowLayout, wales: np.ndarray, period_c: float,
                 period_w: float) -> ScoredEdges:
    """Course and wale edges (``wales``, (m, 2)) with their targets and measures."""
    ce = g.course_edges()
    E = np.concatenate([ce, wales])
    target = np.concatenate([np.full(len(E) - len(wales), float(period_w)),
                             np.full(len(wales), float(period_c))])
    on_row = np.zeros(len(E), dtype=bool)
    wrap = np.zeros(len(E))
    if len(ce):
        a, b = ce[:, 0], ce[:, 1]
        line, closed, last = layout.line, layout.closed, layout.last_of_row
        on_row[:len(ce)] = line[a] == line[b]
        wrap[:len(ce)] = np.where(closed[line[a]] & last[a], layout.length[line[a]], 0.0)
    return ScoredEdges(E, target, on_row, wrap)


def arc_rel(xa: np.ndarray, xb: np.ndarray, wrap: np.ndarray) -> np.ndarray:
    """Relative length error of course edges along their row from arcs ``xa``, ``xb`` (P_w)."""
    return np.abs(xb - xa + wrap) - 1.0


def score(rel: np.ndarray, valid: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(count within 10 %, Σ rel²) over the last axis of relative errors ``rel`` (entries
    where ``valid`` is False left out)."""
    inside = np.abs(rel) <= TOLERANCE
    sq = rel * rel
    if valid is not None:
        inside, sq = inside & valid, np.where(valid, sq, 0.0)
    return inside.sum(axis=-1), sq.sum(axis=-1)


def better(cnt: np.ndarray, dev: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per leading index: the candidate with the most edges within 10 %, then the least Σ rel²,
    and whether it beats candidate ``cur`` (more within, or as many and Σ rel² lower by more
    than ``SCORE_TIE``)."""
    top = cnt.max(axis=-1, keepdims=True)
    best = np.argmin(np.where(cnt == top, dev, np.inf), axis=-1)
    cb, db = np.take_along_axis(cnt, best[..., None], -1)[..., 0], \
        np.take_along_axis(dev, best[..., None], -1)[..., 0]
    cc, dc = np.take_along_axis(cnt, cur[..., None], -1)[..., 0], \
        np.take_along_axis(dev, cur[..., None], -1)[..., 0]
    return best, (cb > cc) | ((cb == cc) & (dc - db > SCORE_TIE))


def share(lengths: np.ndarray, target: float) -> float:
    """Share of ``lengths`` within 10 % of ``target`` (1 when empty), as ``edge_stats``."""
    return float(np.mean(np.abs(lengths / target - 1.0) <= TOLERANCE)) if len(lengths) else 1.0


def course_arcs(g: KnitGraph, layout: RowLayout, s: np.ndarray, pos: np.ndarray,
                period_w: float) -> np.ndarray:
    """Length along the row (P_w) of every course edge, in ``course_edges()`` order: exact arc
    differences of the (unwrapped) arcs ``s``, a closed row's closing edge adding its length;
    an edge between two polylines (none expected) keeps its chord (``pos`` model units)."""
    ce = g.course_edges()
    if len(ce) == 0:
        return np.zeros(0)
    a, b = ce[:, 0], ce[:, 1]
    line, closed, Lp, last = layout.line, layout.closed, layout.length, layout.last_of_row
    d = s[b] - s[a]
    d = np.where(closed[line[a]] & last[a], d + Lp[line[a]], d)
    chord = np.linalg.norm(pos[b] - pos[a], axis=1) / period_w
    return np.where(line[a] == line[b], np.abs(d), chord)
