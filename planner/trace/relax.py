"""Relaxed knit-graph embedding: every node slides along its own course row (AutoKnit-style even
sampling of each row) while the topology stays the traced one.

Why: the traced rows carry the right number of stitches almost everywhere, but near an increase
or decrease the wale level sets bend round the dislocation, so the course ∩ wale intersections
are unevenly spaced along the row. The scheduler uses the topology only; the positions are an
embedding, and a better one is a row sampled evenly, where that does not lengthen or shorten
other edges past their tolerance (the acceptance below).

Conventions and choices:

* **What moves.** Only positions: node i moves along its course polyline (the level set
  ``α ≡ level (mod P_c)`` that the tracer put it on, ``TraceResult.node_course_line``), so it
  stays on the surface and on its row's level set. Its coordinate is the arc length ``s_i``
  along the polyline in the polyline's walking direction (``TraceResult.course_arc``, measured
  as in ``arclength``: chords of each face piece's points). Links, ids, rows and slots are not
  touched. Wale polylines are not followed: a relaxed node generally leaves its wale level set.
* **Units.** The solve runs in units of the wale period ``P_w`` (the target of a course edge);
  every figure reported (``slide``, ``max_slide``, ``mean_slide``) is in units of ``P_w``;
  ``period_c`` is the target of a wale edge in the acceptance; nothing moves across rows.
* **Objective** (linear least squares in the arc positions, re-linearised ``iterations`` times
  for the wale term, whose geometry depends on the positions):
  - *even spacing* (weight ``course_weight``): every course edge (a, b) wants
    ``s_b − s_a = g_row``. A closed row keeps its length L and its N nodes, so ``g = L / N``
    (its closing edge wraps: ``s_first + L − s_last``). An open row (its polyline ends at
    short-row ends, i.e. singular-face centres, or at the boundary) has no length to keep:
    its polyline runs past the first and last stitch to a centre or a border, so its gaps want
    the stitch width, ``g = P_w`` (= 1); its end nodes float, held by the anchor, the wale
    term and the polyline's ends. (Keeping the traced span instead, ``g = span / (N − 1)``,
    gave 0.5–1.2 points fewer course edges within 10 % on sock, cactus and bunny.)
  - *short wale edges* (weight w, each of ``wale_weights``): for a wale edge u → v the
    lateral offset ``(x_v − x_u)·t`` along the mean unit row tangent ``t`` of u and v (in
    units of P_w) wants to be 0, the child above its parent, except where a node has two
    children (an increase: slot 0 wants −½, slot 1 +½, slot 0 being earlier along the row) or
    two parents (a decrease: it wants +½ from its slot-0 parent and −½ from its slot-1
    parent). Moving along the row changes a wale chord only through this offset, so this is
    the wale term a row slide can act on; the row spacing itself (P_c / |∇α|) is left as
    traced.
  - *anchor* (weight ``anchor_weight``): ``s_i − s_i⁰`` wants 0 (fixes the free rotation of
    closed rows and keeps the solve well posed).
* **Hard constraints**, kept on every row by a per-row step back towards the previous iterate
  (each row's constraints involve only its own nodes and hold at the traced positions, so the
  largest step t ∈ [0, 1] that keeps them exists and is found in closed form):
  order along the row (every gap stays ≥ ``min(its traced gap, min_gap · P_w)``, the closing
  gap of a closed row included, so no node passes its neighbour) and, on open rows, the
  polyline's ends (``s ≥ min(s⁰_first, end_margin · P_w)`` and the mirror at the far end).
  ``rows_limited`` counts the rows whose step had to be shortened.
* **Weights.** ``course_weight`` 1 and ``anchor_weight`` 0.05; the wale weight is a trade-off
  (1 keeps wale edges but evens rows less, 0.1 evens rows more and lengthens more wale edges)
  whose best value differs from model to model and row to row, so one relaxation is solved per
  value in ``wale_weights`` (default 0.03, 0.1, 0.3, 1, 3) and the acceptance below picks.
* **Acceptance** (why: a relaxation that evens rows can still lower the share of edges within
  10 %: a row whose stitch count is off, |L/(N P_w) − 1| > 0.1, cannot be brought within 10 %
  by evening, and its slide drags its wale edges sideways). The quantity kept is
  Q = (number of edges within 10 % of their target, − Σ (length / target − 1)²), compared
  lexicographically, course edges against ``period_w`` measured **along their row** (the
  exact arc difference) and wale edges against ``period_c`` by 3-D chords. Course edges are
  not scored by chords because on a coarse faceted tube a chord is longest when both nodes
  sit on facet corners: scoring chords parked nodes there (course chords 52 → 91 % on the
  6-sided curved cylinder while the spacing along the surface did not change), which fits the
  statistic, not the stitches. Candidates of a node: its
  traced arc and s⁰ + t (s − s⁰) for every relaxation s and t = 1/``steps``, …, 1, where a
  row's displacement s − s⁰ is first scaled down so that none of its nodes slides further
  than ``max_slide`` (default 1 P_w: a node further than a stitch from its traced place
  stands for another stitch; measured on the bunny, where 49 nodes slid 1–2.5 P, the cap
  changes the share by −0.3 and +0.1 points at F = 1 and 0.5). Start: every node traced.
  - *row stage*: each row in turn takes, for all its nodes together, the candidate that
    maximises Q over the edges touching the row, when that beats its current one; passes
    until none moves. Any blend of two arc vectors that keep a row's order and ends keeps
    them, so every row state is feasible.
  - *node stage*: each node takes, among its candidates that keep the order with its row
    neighbours (the gap floors above) and the open row's ends, the one maximising Q over its
    own edges, when that beats its current one. Its candidates also include its current arc
    moved by each of ``NUDGES`` (±0.05 … ±0.25 P_w), up to ``NUDGE_ROUNDS`` stages, each
    nudging from where the last left: the relaxations move whole rows smoothly, but a
    decrease's two parents squeezed a little closer (course edge 0.92 instead of 1) bring
    both of its wale edges within 10 % (√(1 + 0.5²) = 1.118 at the ideal half-stitch
    offset); the wale share rises 0.9–2.7 points on bunny, sock and cactus, the course
    share may give a little (one course edge traded for a wale edge raises Q too). Nodes
    move one colour of a greedy colouring at a time (nodes of one colour share no edge, so
    their gains add exactly); passes until none moves.
  Every accepted move changes only the edges it scores and raises their Q, so the total Q
  rises strictly at each move: the result is a fixed point, reached in finitely many moves,
  and **the share of all edges within 10 % (course edges along the surface) is never below
  the traced one** (equal when no candidate helps); the 3-D chord share ``edge_stats``
  reports usually rises with it but is not guaranteed. Node-stage moves trade the even
  sampling of a row for edges within 10 % only where they gain; ``accept=False`` returns the
  first relaxation unchecked (for comparison), ``nodes=False`` stops after the row stage.
* **Surface.** ``course_surface`` holds every course edge's length along its row: for a node
  on its polyline the arc difference is exact (the closing edge of a closed row adds L), so
  ``surface`` reports the course share within 10 % along the surface, relaxed and traced,
  beside the 3-D chords (chords cut corners where a row bends over mesh edges). Relaxed nodes
  leave their wale polylines, so no surface length is defined for their wale edges.
* **Positions** are read back exactly on the polyline: the face piece segment holding arc s,
  its face, the barycentric coordinates interpolated on that segment (so ≥ 0 up to rounding)
  and the 3-D point; closed rows take s mod L.

The course polylines are read from the pieces and chains the tracer kept
(``TraceResult.course_pieces``, ``course_chains``); a trace without them (built elsewhere) has
them rebuilt from ``TraceResult.course`` with the tracer's own functions (``curves``,
``polylines``): the same arrays, so the same result bit for bit. Each traced polyline is
matched to one of them through the face segment nearest to one of its nodes (closed flag and
length must agree), its direction is the reading (arc or L − arc) that puts its nodes where
the tracer put them, and any node further than
``MATCH_TOL`` P_w from that point raises ``RelaxError`` (no silent guess).

**Where each part lives** (records, one concept a module; arrays documented with what they
are indexed by and their units): ``relax_params`` (``RelaxParams``, ``RelaxError``),
``relax_polylines`` (``CoursePolylines``: segment tables, matching and orienting),
``relax_layout`` (``RowLayout``, ``RowLimits``, ``step_rows``), ``relax_objective`` (the
least-squares terms, ``relax_once``), ``relax_candidates`` (``Candidates``, ``Acceptance``),
``relax_score`` (``ScoredEdges``, Q), ``relax_accept_rows`` and ``relax_accept_nodes`` (the
two stages); tolerances in ``planner.trace.tolerances``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planner.knitgraph.graph import KnitGraph
from planner.mesh.record import Mesh
from planner.trace.relax_accept_nodes import accept_nodes
from planner.trace.relax_accept_rows import accept_rows
from planner.trace.relax_candidates import candidates, nudged
from planner.trace.relax_layout import RowLayout, RowLimits, row_layout, row_limits
from planner.trace.relax_objective import relax_once, spacing_terms, wale_edges
from planner.trace.relax_params import (
    MAX_PASSES,
    NUDGE_ROUNDS,
    NUDGES,
    WALE_WEIGHTS,
    RelaxError,
    RelaxParams,
)
from planner.trace.relax_polylines import CoursePolylines, course_polylines, node_polylines
from planner.trace.relax_score import course_arcs, scored_edges, share
from planner.trace.tolerances import MATCH_TOL
from planner.trace.tracer import TraceResult

__all__ = ["MATCH_TOL", "MAX_PASSES", "NUDGES", "NUDGE_ROUNDS", "WALE_WEIGHTS",
           "RelaxError", "RelaxParams", "RelaxedEmbedding", "relax_rows"]


@dataclass
class RelaxedEmbedding:
    """Relaxed positions of a traced knit graph (same node ids and links)."""

    positions: np.ndarray  # (n, 3)
    node_faces: np.ndarray  # (n,) face holding each relaxed node
    node_bary: np.ndarray  # (n, 3) barycentric coordinates in that face
    course_arc: np.ndarray  # (n,) arc length along the course polyline (walking direction)
    slide: np.ndarray  # (n,) |s − s⁰| / P_w
    course_surface: np.ndarray  # (m,) course edge lengths along their rows (course_edges order)
    rows_limited: int  # rows whose step was shortened to keep order or ends
    rows_moved: int  # rows that took a relaxed candidate in the row stage (others as traced)
    rows: int
    nodes_moved: int  # nodes that changed candidate in the node stage
    iterations: int
    passes: tuple[int, int]  # acceptance passes (row stage, node stage; the last moved none)
    surface: dict  # course shares within 10 % along the surface, relaxed and level set
    seconds: float

    @property
    def max_slide(self) -> float:
        return float(self.slide.max()) if len(self.slide) else 0.0

    @property
    def mean_slide(self) -> float:
        return float(self.slide.mean()) if len(self.slide) else 0.0

    def graph(self, traced: KnitGraph) -> KnitGraph:
        """``traced`` with the relaxed positions (links copied, not shared)."""
        return KnitGraph(self.positions.copy(), traced.row_in.copy(), traced.row_out.copy(),
                         traced.col_in.copy(), traced.col_out.copy())

    def to_dict(self) -> dict:
        return {"max_slide_P": self.max_slide, "mean_slide_P": self.mean_slide,
                "moved_over_0.1P": int(np.sum(self.slide > 0.1)),
                "rows_limited": self.rows_limited, "rows_moved": self.rows_moved,
                "rows": self.rows, "nodes_moved_alone": self.nodes_moved,
                "iterations": self.iterations, "acceptance_passes": list(self.passes),
                "surface": dict(self.surface),
                "seconds": self.seconds}


@dataclass(frozen=True)
class _Chosen:
    """The arcs the acceptance left (P_w, unwrapped), each node's candidate (0: traced, so
    its point, face and barycentrics are the tracer's) and the stage counts."""

    arcs: np.ndarray  # (n,)
    choice: np.ndarray | None  # (n,); None without acceptance (``accept=False``)
    rows_moved: int
    nodes_moved: int
    passes: tuple[int, int]


def relax_rows(mesh: Mesh, trace: TraceResult, period_c: float, period_w: float, *,
               course_weight: float = 1.0, wale_weights: tuple[float, ...] = WALE_WEIGHTS,
               anchor_weight: float = 0.05, iterations: int = 3, min_gap: float = 0.05,
               end_margin: float = 0.01, steps: int = 4, accept: bool = True,
               nodes: bool = True, max_slide: float = 1.0,
               nudges: tuple[float, ...] = NUDGES) -> RelaxedEmbedding:
    """Slide every node along its course polyline (module docstring): one least-squares
    relaxation per wale weight (closed rows toward L / N spacing, open rows toward
    ``period_w``), then per-row and per-node acceptance, so the share of edges
    within 10 % of their target (course ``period_w`` along the row, wale ``period_c``) never
    falls.
    ``accept=False`` keeps the relaxation with the first wale weight as it is (for comparison);
    ``nodes=False`` stops after the row stage; ``max_slide`` (P_w) caps every candidate's
    slide; ``nudges`` (P_w) are the node stage's extra candidates (() for none). Figures
    returned are
    in units of ``period_w``. Raises ``RelaxError`` for bad parameters or a trace whose
    polylines do not match its nodes."""
    t0 = time.perf_counter()
    params = RelaxParams(period_c, period_w, course_weight, wale_weights, anchor_weight,
                         iterations, min_gap, end_margin, steps, accept, nodes, max_slide,
                         nudges)
    if trace.course_arc is None or trace.node_course_line is None:
        raise RelaxError("relax: the trace carries no course arc lengths (course_arc)")
    g = trace.graph
    n = g.n
    if n == 0:
        return RelaxedEmbedding(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros((0, 3)),
                                np.zeros(0), np.zeros(0), np.zeros(0), 0, 0, 0, 0, 0, (0, 0), {},
                                time.perf_counter() - t0)
    P = float(period_w)
    curves, line = node_polylines(course_polylines(mesh, trace), trace, P)
    arc = np.asarray(trace.course_arc, dtype=float)
    layout = row_layout(g, line, arc, curves.closed, curves.total, P)
    limits = row_limits(layout, params.min_gap, params.end_margin)
    spacing = spacing_terms(layout)
    wales = wale_edges(g)
    runs = [relax_once(curves, layout, limits, spacing, wales, params, w)
            for w in (params.wale_weights if accept else params.wale_weights[:1])]
    limited = np.logical_or.reduce([r.limited for r in runs])
    if accept:
        chosen = _accepted(curves, layout, limits, g, [r.arcs for r in runs], wales.ends,
                           params)
    else:
        chosen = _Chosen(runs[0].arcs, None, len(layout.rows), 0, (0, 0))
    return _embedding(curves, layout, g, trace, chosen, arc, params, int(limited.sum()), t0)


def _accepted(curves: CoursePolylines, layout: RowLayout, limits: RowLimits, g: KnitGraph,
              solutions: list[np.ndarray], wales: np.ndarray, params: RelaxParams) -> _Chosen:
    """The row stage, then (``params.nodes``) up to ``NUDGE_ROUNDS`` node stages, each with
    the nudges of the state the last one left."""
    P = float(params.period_w)
    cands = candidates(curves, layout, solutions, g.positions, P, params.steps,
                       params.max_slide)
    edges = scored_edges(g, layout, wales, params.period_c, P)
    row_stage = accept_rows(layout, edges, cands)
    choice, nodes_moved, node_passes = row_stage.choice, 0, 0
    if params.nodes:
        start = choice
        for _ in range(NUDGE_ROUNDS if params.nudges else 1):  # nudged from the last state
            cands = nudged(curves, layout, cands, choice, P, params.max_slide, params.nudges)
            stage = accept_nodes(layout, limits, edges, cands, choice)
            node_passes += stage.passes
            same = np.array_equal(stage.choice, choice)
            choice = stage.choice
            if same:
                break
        nodes_moved = int(np.sum(choice != start))
    return _Chosen(cands.arcs[choice, np.arange(len(choice))], choice, row_stage.moved,
                   nodes_moved, (row_stage.passes, node_passes))


def _embedding(curves: CoursePolylines, layout: RowLayout, g: KnitGraph, trace: TraceResult,
               chosen: _Chosen, arc: np.ndarray, params: RelaxParams, rows_limited: int,
               t0: float) -> RelaxedEmbedding:
    """The chosen arcs read back on the polylines (nodes left traced keep the tracer's point,
    face and barycentrics bit for bit), their slides and the course shares along the
    surface."""
    P = float(params.period_w)
    s, s0, line = chosen.arcs, layout.s0, layout.line
    face, bary, pos, _ = curves.at(line, layout.wrap(s) * P)
    out_arc = layout.wrap(s) * P
    if chosen.choice is not None:
        kept = chosen.choice == 0
        pos[kept], face[kept] = g.positions[kept], np.asarray(trace.node_faces)[kept]
        bary[kept] = np.asarray(trace.node_bary)[kept]
        out_arc[kept] = arc[kept]
    moved = np.abs(s - s0)
    Lp = layout.length[line]
    around = layout.closed[line]  # on a closed row the slide is the shorter way round
    moved[around] = np.minimum(np.mod(moved[around], Lp[around]),
                               Lp[around] - np.mod(moved[around], Lp[around]))
    course_srf = course_arcs(g, layout, s, pos, P) * P
    raw_srf = course_arcs(g, layout, s0, g.positions, P) * P
    shares = {"course_within_10pct": share(course_srf, P),
              "course_within_10pct_level_set": share(raw_srf, P)}
    return RelaxedEmbedding(pos, face, bary, out_arc, moved, course_srf, rows_limited,
                            chosen.rows_moved, len(layout.rows), chosen.nodes_moved,
                            params.iterations, chosen.passes, shares,
                            time.perf_counter() - t0)
