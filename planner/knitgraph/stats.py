"""Edge-length statistics of a knit graph against the stripe periods (paper §5, supp. §4).

A course edge joins neighbours along a row, so its target length is the wale period ``P_w``;
a wale edge joins consecutive rows, so its target is the course period ``P_c``. By default
lengths are 3-D chords between node positions (what the issue asks for); a caller with the
tracer's arc lengths may pass lengths measured along the surface instead
(``TraceResult.surface_lengths``), which do not cut the corners where a row bends over a mesh
edge (at periods near the mesh edge length chords run up to ~13 % short there).
"Within 10 %" means ``|L / target − 1| ≤ 0.1``. Histograms are
of ``L / target`` over ``HIST_EDGES`` (the last bin also counts everything beyond).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.knitgraph.graph import KnitGraph

HIST_EDGES = np.round(np.arange(0.0, 2.0001, 0.05), 2)
TOLERANCE = 0.10


@dataclass
class LengthStats:
    count: int
    target: float
    mean: float
    median: float
    within: float  # share within TOLERANCE of the target (0..1; 1 when there are no edges)
    histogram: list[int]  # counts per bin of L / target (bins HIST_EDGES)

    def to_dict(self) -> dict:
        return {"count": self.count, "target": self.target, "mean": self.mean,
                "median": self.median, "within_10pct": self.within,
                "bins": HIST_EDGES.tolist(), "histogram": self.histogram}


@dataclass
class EdgeStats:
    course: LengthStats
    wale: LengthStats

    @property
    def within(self) -> float:
        """Share of all edges (course and wale) within the tolerance of their target."""
        n = self.course.count + self.wale.count
        if n == 0:
            return 1.0
        return (self.course.within * self.course.count + self.wale.within * self.wale.count) / n

    def to_dict(self) -> dict:
        return {"course": self.course.to_dict(), "wale": self.wale.to_dict(),
                "within_10pct": self.within}


def _lengths(graph: KnitGraph, edges: np.ndarray) -> np.ndarray:
    if len(edges) == 0:
        return np.zeros(0)
    return np.linalg.norm(graph.positions[edges[:, 1]] - graph.positions[edges[:, 0]], axis=1)


def _stats(lengths: np.ndarray, target: float) -> LengthStats:
    if target <= 0:
        raise ValueError(f"target length must be positive, got {target}")
    rel = lengths / target
    hist, _ = np.histogram(np.minimum(rel, HIST_EDGES[-1]), bins=HIST_EDGES)
    n = len(rel)
    return LengthStats(n, float(target), float(lengths.mean()) if n else 0.0,
                       float(np.median(lengths)) if n else 0.0,
                       float(np.mean(np.abs(rel - 1.0) <= TOLERANCE)) if n else 1.0,
                       [int(c) for c in hist])


def edge_stats(graph: KnitGraph, period_c: float, period_w: float,
               lengths: tuple[np.ndarray, np.ndarray] | None = None) -> EdgeStats:
    """Course edges against ``period_w``, wale edges against ``period_c``. ``lengths`` =
    (course, wale) replaces the chords, in the order of ``course_edges()`` / ``wale_edges()``."""
    ce, we = graph.course_edges(), graph.wale_edges()
    lc, lw = (_lengths(graph, ce), _lengths(graph, we)) if lengths is None else lengths
    if len(lc) != len(ce) or len(lw) != len(we):
        raise ValueError(f"lengths must hold {len(ce)} course and {len(we)} wale values, got "
                         f"{len(lc)} and {len(lw)}")
    return EdgeStats(_stats(np.asarray(lc, float), period_w), _stats(np.asarray(lw, float),
                                                                     period_c))
