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
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from planner.errors import KnitStationError
from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitgraph.stats import TOLERANCE
from planner.mesh.record import Mesh
from planner.trace.curves import edge_crossings, piece_arrays
from planner.trace.polylines import chain_flat
from planner.trace.tracer import TraceResult

MATCH_TOL = 1e-6  # × P_w: a traced node must lie this close to its rebuilt polyline
WALE_WEIGHTS = (0.03, 0.1, 0.3, 1.0, 3.0)  # one relaxation each (module docstring)
# node-stage candidates: the row-stage arc moved by these (P_w; module docstring)
NUDGES = (-0.25, -0.2, -0.15, -0.1, -0.05, 0.05, 0.1, 0.15, 0.2, 0.25)
NUDGE_ROUNDS = 2  # node stages, each with the nudges of the state the last one left
MAX_PASSES = 100  # acceptance passes (a safeguard: every move raises a bounded total)


class RelaxError(KnitStationError):
    """The trace cannot be relaxed (its course polylines do not match its nodes)."""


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


@dataclass
class _Curves:
    """Segments of all course polylines in walking order, concatenated polyline by polyline."""

    face: np.ndarray  # (S,) face of each segment
    b0: np.ndarray  # (S, 3) barycentric start
    b1: np.ndarray  # (S, 3) barycentric end
    p0: np.ndarray  # (S, 3) 3-D start
    p1: np.ndarray  # (S, 3)
    start: np.ndarray  # (S,) arc where the segment starts, along its polyline
    length: np.ndarray  # (S,)
    first: np.ndarray  # (L + 1,) first segment of each polyline
    total: np.ndarray  # (L,) polyline length
    base: np.ndarray  # (L,) running arc where each polyline starts (all polylines in a row)
    closed: np.ndarray  # (L,) bool
    flip: np.ndarray  # (L,) bool: the tracer walks this polyline the other way
    gstart: np.ndarray  # (S,) running arc where each segment starts (start + its line's base)

    def at(self, line: np.ndarray, s: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(face, bary, 3-D point, unit tangent) at the tracer's arc ``s`` (within [0, L]) on
        polylines ``line``, the tangent in the tracer's walking direction."""
        f = self.flip[line]
        face, b, p, tan = self.at_rebuilt(line, np.where(f, self.total[line] - s, s))
        return face, b, p, np.where(f[:, None], -tan, tan)

    def points(self, line: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The 3-D points of ``at`` alone."""
        f = self.flip[line]
        return self.points_rebuilt(line, np.where(f, self.total[line] - s, s))

    def at_rebuilt(self, line: np.ndarray, s: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As ``at`` for arcs in the rebuilt polylines' own walking direction."""
        j, t = self._locate(line, s)
        b = self.b0[j] + t[:, None] * (self.b1[j] - self.b0[j])
        p = self.p0[j] + t[:, None] * (self.p1[j] - self.p0[j])
        d = self.p1[j] - self.p0[j]
        tan = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
        return self.face[j], b, p, tan

    def points_rebuilt(self, line: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The 3-D points of ``at_rebuilt`` alone."""
        j, t = self._locate(line, s)
        return self.p0[j] + t[:, None] * (self.p1[j] - self.p0[j])

    def _locate(self, line: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, fraction along it) of the rebuilt arcs ``s`` on polylines ``line``."""
        lo, hi = self.first[line], self.first[line + 1] - 1
        # arcs restart at 0 on every polyline: search the global running arc instead
        j = np.searchsorted(self.gstart, self.base[line] + s, side="right") - 1
        j = np.clip(j, lo, hi)
        return j, np.clip((s - self.start[j]) / np.maximum(self.length[j], 1e-300), 0.0, 1.0)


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
    for name, v in (("period_c", period_c), ("period_w", period_w),
                    ("course_weight", course_weight), ("anchor_weight", anchor_weight),
                    ("min_gap", min_gap)):
        if not (np.isfinite(v) and v > 0):
            raise RelaxError(f"relax: {name} = {v!r} must be a positive number")
    if not max_slide > 0:  # NaN fails too; inf means no cap
        raise RelaxError(f"relax: max_slide = {max_slide!r} must be a positive number of P_w "
                         "(inf for no cap)")
    for name, v in (("end_margin", end_margin),):
        if not (np.isfinite(v) and v >= 0):
            raise RelaxError(f"relax: {name} = {v!r} must be a number ≥ 0")
    ww = tuple(wale_weights)
    if not ww or not all(np.isfinite(w) and w >= 0 for w in ww):
        raise RelaxError(f"relax: wale_weights = {wale_weights!r} must be one or more numbers "
                         "≥ 0")
    for name, v in (("iterations", iterations), ("steps", steps)):
        if not (isinstance(v, int) and v >= 1):
            raise RelaxError(f"relax: {name} = {v!r} must be a whole number ≥ 1")
    if trace.course_arc is None or trace.node_course_line is None:
        raise RelaxError("relax: the trace carries no course arc lengths (course_arc)")
    g = trace.graph
    n = g.n
    if n == 0:
        return RelaxedEmbedding(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros((0, 3)),
                                np.zeros(0), np.zeros(0), np.zeros(0), 0, 0, 0, 0, 0, (0, 0), {},
                                time.perf_counter() - t0)
    P = float(period_w)
    curves = _course_curves(mesh, trace)
    line = _match(curves, trace, P)  # rebuilt polyline of every node
    closed, L = curves.closed, curves.total
    _orient(curves, trace, line, P)
    arc = np.asarray(trace.course_arc, dtype=float)
    rows = _rows_by_arc(g, line, arc)
    s0 = arc / P  # unknowns in units of P_w
    Lp = L / P
    A_spacing, b_spacing, gaps = _spacing_terms(rows, line, closed, Lp, s0, n)
    lower, upper = _bounds(rows, line, closed, Lp, s0, end_margin)
    we = g.wale_edges()
    offsets = _split_offsets(g, we)
    limited = np.zeros(len(rows), dtype=bool)
    solutions = []
    for w in ww if accept else ww[:1]:
        s = s0.copy()
        for _ in range(iterations):
            _, _, p, tan = curves.at(line, _wrap(s, line, closed, Lp) * P)
            A_w, b_w = _wale_terms(we, p / P, tan, s, n, offsets)
            A = sp.vstack([course_weight * A_spacing, w * A_w,
                           anchor_weight * sp.identity(n, format="csr")]).tocsr()
            b = np.concatenate([course_weight * b_spacing, w * b_w, anchor_weight * s0])
            target = spsolve((A.T @ A).tocsc(), A.T @ b)  # SPD: the anchor rows give ≥ w² I
            s, lim = _step(rows, closed[[line[r[0]] for r in rows]], Lp, s, target, gaps,
                           min_gap, lower, upper, line)
            limited |= lim
        solutions.append(s)
    rows_moved, nodes_moved, passes = len(rows), 0, (0, 0)
    s = solutions[0]
    if accept:
        x, cpos = _candidates(curves, rows, line, closed, Lp, s0, solutions, P, steps,
                              max_slide)
        cpos[0] = g.positions  # exactly the traced points (re-read ones differ by rounding)
        E = np.concatenate([g.course_edges(), we])
        target = np.concatenate([np.full(len(E) - len(we), P), np.full(len(we),
                                                                      float(period_c))])
        along = _along_rows(g, rows, line, closed, Lp, len(E))
        choice = np.zeros(n, dtype=np.int64)
        rows_moved, row_passes = _accept_rows(rows, E, target, cpos, x, along, choice)
        node_passes = 0
        if nodes:
            floors = [np.minimum(gp, min_gap) for gp in gaps]
            start = choice.copy()
            for _ in range(NUDGE_ROUNDS if nudges else 1):  # nudged from the last state
                x, cpos = _nudged(curves, line, closed, Lp, s0, x, cpos, choice, P,
                                  max_slide, tuple(nudges))
                before = choice.copy()
                _, more = _accept_nodes(rows, line, closed, Lp, x, cpos, E, target, choice,
                                        floors, lower, upper, along)
                node_passes += more
                if np.array_equal(choice, before):
                    break
            nodes_moved = int(np.sum(choice != start))
        s = x[choice, np.arange(n)]
        passes = (row_passes, node_passes)
    face, bary, pos, _ = curves.at(line, _wrap(s, line, closed, Lp) * P)
    if accept:  # nodes left traced keep the tracer's point, face and barycentrics bit for bit
        kept = choice == 0
        pos[kept], face[kept] = g.positions[kept], np.asarray(trace.node_faces)[kept]
        bary[kept] = np.asarray(trace.node_bary)[kept]
    out_arc = _wrap(s, line, closed, Lp) * P
    if accept:
        out_arc[kept] = arc[kept]
    moved = np.abs(s - s0)
    around = closed[line]  # on a closed row the slide is the shorter way round
    moved[around] = np.minimum(np.mod(moved[around], Lp[line][around]),
                               Lp[line][around] - np.mod(moved[around], Lp[line][around]))
    course_srf = _course_arcs(g, rows, line, closed, Lp, s, pos, P) * P
    raw_srf = _course_arcs(g, rows, line, closed, Lp, s0, g.positions, P) * P
    shares = {"course_within_10pct": _share(course_srf, P),
              "course_within_10pct_level_set": _share(raw_srf, P)}
    return RelaxedEmbedding(pos, face, bary, out_arc, moved, course_srf,
                            int(limited.sum()), rows_moved, len(rows), nodes_moved, iterations,
                            passes, shares, time.perf_counter() - t0)


def _share(lengths: np.ndarray, target: float) -> float:
    """Share of ``lengths`` within 10 % of ``target`` (1 when empty), as ``edge_stats``."""
    return float(np.mean(np.abs(lengths / target - 1.0) <= TOLERANCE)) if len(lengths) else 1.0


def _course_arcs(g: KnitGraph, rows, line, closed, Lp, s, pos, P) -> np.ndarray:
    """Length along the row (units of P_w) of every course edge, in ``course_edges()`` order:
    exact arc differences of the (unwrapped) arcs ``s``, a closed row's closing edge adding
    its length; an edge between two polylines (none expected) keeps its chord."""
    ce = g.course_edges()
    if len(ce) == 0:
        return np.zeros(0)
    a, b = ce[:, 0], ce[:, 1]
    last = np.zeros(g.n, dtype=bool)
    last[[r[-1] for r in rows]] = True
    d = s[b] - s[a]
    d = np.where(closed[line[a]] & last[a], d + Lp[line[a]], d)
    chord = np.linalg.norm(pos[b] - pos[a], axis=1) / P
    return np.where(line[a] == line[b], np.abs(d), chord)


def _course_curves(mesh: Mesh, trace: TraceResult) -> _Curves:
    """The course polylines as segment tables: from the pieces and chains the tracer kept
    (``TraceResult.course_pieces`` / ``course_chains``), else rebuilt from ``trace.course``
    with the tracer's own functions (the same arrays either way)."""
    pa, flat, closed = trace.course_pieces, trace.course_chains, trace.course_line_closed
    if pa is None or flat is None or closed is None:
        cross = edge_crossings(mesh, trace.course)
        pa = piece_arrays(mesh, trace.course, cross)
        lines, flat = chain_flat(pa.face, pa.ends, len(cross.t))
        closed = [pl.closed for pl in lines]
    closed = np.asarray(closed, dtype=bool)
    if len(closed) != len(flat.counts):
        raise RelaxError(f"relax: the trace carries {len(flat.counts)} course chains but "
                         f"{len(closed)} closed flags")
    # every part's points, in walking order (a reversed part read from its last point)
    faces = pa.face[flat.piece]
    k = pa.counts[flat.piece]
    ramp = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
    pidx = np.where(np.repeat(flat.rev, k), np.repeat(pa.start[flat.piece + 1] - 1, k) - ramp,
                    np.repeat(pa.start[flat.piece], k) + ramp)
    allb = pa.bary[pidx]
    x = mesh.vertices[mesh.faces]
    allp = np.einsum("pi,pij->pj", allb, x[np.repeat(faces, k)])
    # segments: consecutive points inside one part (a part's last point starts no segment)
    keep = np.ones(len(allb), dtype=bool)
    keep[np.cumsum(k) - 1] = False
    i0 = np.nonzero(keep)[0]
    seg_len = np.linalg.norm(allp[i0 + 1] - allp[i0], axis=1)
    segs_per_part = k - 1
    part_off = np.concatenate([[0], np.cumsum(flat.counts)]).astype(int)
    segs_per_line = np.add.reduceat(segs_per_part, part_off[:-1]) if len(closed) else \
        np.zeros(0, dtype=np.int64)
    first = np.concatenate([[0], np.cumsum(segs_per_line)]).astype(np.int64)
    csum = np.concatenate([[0.0], np.cumsum(seg_len)])
    start = csum[:-1] - np.repeat(csum[first[:-1]], segs_per_line)
    total = csum[first[1:]] - csum[first[:-1]]
    base = csum[first[:-1]]
    return _Curves(np.repeat(faces, segs_per_part), allb[i0], allb[i0 + 1], allp[i0],
                   allp[i0 + 1], start, seg_len, first, total, base, closed,
                   np.zeros(len(closed), dtype=bool),
                   start + base[np.repeat(np.arange(len(total)), np.diff(first))])


def _match(curves: _Curves, trace: TraceResult, P: float) -> np.ndarray:
    """(n,) rebuilt polyline of every node: the one whose segment in the node's face passes
    nearest to one node of each traced polyline (so the result does not rest on both lists
    having the same order); closed flags and lengths must agree."""
    tline = np.asarray(trace.node_course_line, dtype=np.int64)
    pos = trace.graph.positions
    faces = np.asarray(trace.node_faces, dtype=np.int64)
    seg_line = np.repeat(np.arange(len(curves.total)), np.diff(curves.first))
    by_face = np.argsort(curves.face, kind="stable")
    sorted_faces = curves.face[by_face]
    mapping = np.full(int(tline.max()) + 1, -1, dtype=np.int64)
    reps = np.unique(tline, return_index=True)[1]
    for i in reps.tolist():
        a, b = np.searchsorted(sorted_faces, [faces[i], faces[i] + 1])
        segs = by_face[a:b]
        if not len(segs):
            raise RelaxError(f"relax: no course polyline passes through face {faces[i]} of "
                             f"node {i}")
        d = curves.p1[segs] - curves.p0[segs]
        t = np.clip(np.einsum("ij,ij->i", pos[i] - curves.p0[segs], d)
                    / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
        gap = np.linalg.norm(curves.p0[segs] + t[:, None] * d - pos[i], axis=1)
        mapping[tline[i]] = seg_line[segs[int(np.argmin(gap))]]
    used = np.unique(tline)
    m = mapping[used]
    if len(np.unique(m)) != len(m):
        raise RelaxError("relax: two traced course polylines match one rebuilt polyline")
    if trace.course_line_closed is not None and not np.array_equal(
            curves.closed[m], np.asarray(trace.course_line_closed, dtype=bool)[used]):
        raise RelaxError("relax: a rebuilt course polyline is closed where the traced one is "
                         "open (or the reverse)")
    if trace.course_line_lengths is not None and not np.allclose(
            curves.total[m], np.asarray(trace.course_line_lengths)[used], rtol=1e-9,
            atol=1e-9 * P):
        raise RelaxError("relax: the rebuilt course polylines differ in length from the trace")
    return mapping[tline]


def _orient(curves: _Curves, trace: TraceResult, line: np.ndarray, P: float) -> None:
    """Set ``curves.flip``: the tracer may have reversed a polyline (its arc is then L − the
    rebuilt arc); pick, per polyline, the reading that puts the nodes where they are."""
    arc = np.asarray(trace.course_arc, dtype=float)
    L = curves.total[line]
    pos = trace.graph.positions
    err = []
    for cand in (arc, L - arc):
        p = curves.points_rebuilt(line, np.clip(cand, 0.0, L))
        err.append(np.linalg.norm(p - pos, axis=1))
    n_lines = len(curves.total)
    fwd = np.bincount(line, err[0], minlength=n_lines)
    rev = np.bincount(line, err[1], minlength=n_lines)
    flip = rev < fwd
    worst = np.where(flip[line], err[1], err[0])
    if worst.max() > MATCH_TOL * P:
        i = int(np.argmax(worst))
        raise RelaxError(f"relax: node {i} lies {worst[i]:.3g} from its rebuilt course "
                         f"polyline {line[i]} (tolerance {MATCH_TOL} P_w)")
    curves.flip = flip


def _rows_by_arc(g: KnitGraph, line: np.ndarray, arc: np.ndarray) -> list[np.ndarray]:
    """Node ids of every course polyline in arc order; checked against the row links."""
    order = np.lexsort((arc, line))
    cuts = np.nonzero(np.diff(line[order]))[0] + 1
    rows = np.split(order, cuts)
    for r in rows:
        if len(r) > 1 and not np.array_equal(g.row_out[r[:-1]], r[1:]):
            raise RelaxError(f"relax: the nodes of course polyline {line[r[0]]} are not linked "
                             "in arc order")
    return rows


def _spacing_terms(rows, line, closed, Lp, s0, n):
    """Rows of (s_b − s_a = g) and the traced gaps (closing gap last on closed rows)."""
    ri, ci, vals, rhs, gaps = [], [], [], [], []
    k = 0
    for r in rows:
        m = len(r)
        lid = line[r[0]]
        if m < 2:
            gaps.append(np.zeros(0))
            continue
        a, b = r[:-1], r[1:]
        gap = s0[b] - s0[a]
        if closed[lid]:
            target = Lp[lid] / m
            a, b = np.append(a, r[-1]), np.append(b, r[0])
            wrap = np.zeros(m)
            wrap[-1] = Lp[lid]
            gap = np.append(gap, s0[r[0]] + Lp[lid] - s0[r[-1]])
        else:
            target = 1.0  # the stitch width P_w
            wrap = np.zeros(m - 1)
        e = len(a)
        ri += [np.arange(k, k + e)] * 2
        ci += [b, a]
        vals += [np.ones(e), -np.ones(e)]
        rhs.append(target - wrap)
        gaps.append(gap)
        k += e
    if k == 0:
        return sp.csr_matrix((0, n)), np.zeros(0), gaps
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(ri), np.concatenate(ci))),
                      shape=(k, n))
    return A, np.concatenate(rhs), gaps


def _split_offsets(g: KnitGraph, we: np.ndarray) -> np.ndarray:
    """Target lateral offset (units of P_w) of every wale edge u → v: 0, except at an increase
    (u has two col_out: slot 0 sits half a stitch before u, slot 1 half after) and a decrease
    (v has two col_in: v sits half a stitch after its slot-0 parent, before its slot-1)."""
    if len(we) == 0:
        return np.zeros(0)
    u, v = we[:, 0], we[:, 1]
    two_out = (g.col_out[u] != NONE).all(axis=1)
    two_in = (g.col_in[v] != NONE).all(axis=1)
    half = 0.5
    d = np.where(two_out, np.where(g.col_out[u, 0] == v, -half, half), 0.0)
    d += np.where(two_in, np.where(g.col_in[v, 0] == u, half, -half), 0.0)
    return d


def _wale_terms(we: np.ndarray, p: np.ndarray, tan: np.ndarray, s: np.ndarray, n: int,
                offsets: np.ndarray):
    """Linearised lateral offsets of the wale edges at the current positions p (units of P),
    wanting ``offsets``."""
    if len(we) == 0:
        return sp.csr_matrix((0, n)), np.zeros(0)
    u, v = we[:, 0], we[:, 1]
    t = tan[u] + tan[v]
    t /= np.maximum(np.linalg.norm(t, axis=1), 1e-300)[:, None]
    d = np.einsum("ij,ij->i", p[v] - p[u], t)
    cu, cv = np.einsum("ij,ij->i", tan[u], t), np.einsum("ij,ij->i", tan[v], t)
    m = len(we)
    A = sp.csr_matrix((np.concatenate([cv, -cu]), (np.tile(np.arange(m), 2),
                                                   np.concatenate([v, u]))), shape=(m, n))
    return A, offsets - d + cv * s[v] - cu * s[u]  # d + cv δv − cu δu = offset


def _bounds(rows, line, closed, Lp, s0, end_margin):
    """Per row (lower bound of the first node, upper bound of the last); ±inf on closed rows."""
    lo, hi = [], []
    for r in rows:
        lid = line[r[0]]
        if closed[lid]:
            lo.append(-np.inf)
            hi.append(np.inf)
        else:
            lo.append(min(s0[r[0]], end_margin))
            hi.append(max(s0[r[-1]], Lp[lid] - end_margin))
    return np.array(lo), np.array(hi)


def _step(rows, row_closed, Lp, s, target, gaps0, min_gap, lower, upper, line):
    """Move each row from s towards target as far as (≤ 1) its order and ends allow (all rows
    at once: the gaps of every row, closing gap last, then a per-row minimum of the limits)."""
    k_of = np.repeat(np.arange(len(rows)), [len(r) for r in rows])
    nodes = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    lim = np.full(len(rows), np.inf)
    many = np.array([len(r) > 1 for r in rows], dtype=bool)
    if many.any():
        a = nodes[:-1][k_of[:-1] == k_of[1:]]
        b = nodes[1:][k_of[:-1] == k_of[1:]]
        kg = k_of[1:][k_of[:-1] == k_of[1:]]
        cur, new = s[b] - s[a], target[b] - target[a]
        cl = np.flatnonzero(many & row_closed)
        if len(cl):  # closing gap of each closed row, after its other gaps
            r0 = np.array([rows[k][0] for k in cl.tolist()], dtype=np.int64)
            r1 = np.array([rows[k][-1] for k in cl.tolist()], dtype=np.int64)
            L = Lp[line[r0]]
            cur = np.concatenate([cur, s[r0] + L - s[r1]])
            new = np.concatenate([new, target[r0] + L - target[r1]])
            kg = np.concatenate([kg, cl])
        o = np.argsort(kg, kind="stable")
        cur, new, kg = cur[o], new[o], kg[o]
        floor = np.minimum(np.concatenate([gaps0[k] for k in np.flatnonzero(many).tolist()]),
                           min_gap)
        bad = new < floor
        np.minimum.at(lim, kg[bad], (cur[bad] - floor[bad]) / (cur[bad] - new[bad]))
    first = np.array([r[0] for r in rows], dtype=np.int64)
    last = np.array([r[-1] for r in rows], dtype=np.int64)
    lo = target[first] < lower
    lim[lo] = np.minimum(lim[lo], (s[first][lo] - lower[lo]) / (s[first][lo]
                                                                 - target[first][lo]))
    hi = target[last] > upper
    lim[hi] = np.minimum(lim[hi], (upper[hi] - s[last][hi]) / (target[last][hi]
                                                               - s[last][hi]))
    t = np.where(np.isfinite(lim), np.clip(lim, 0.0, 1.0), 1.0)
    out = s.copy()
    out[nodes] = s[nodes] + t[k_of] * (target[nodes] - s[nodes])
    return out, t < 1.0


def _wrap(s: np.ndarray, line: np.ndarray, closed: np.ndarray, Lp: np.ndarray) -> np.ndarray:
    """Arc in [0, L]: closed rows modulo their length, open rows clipped (rounding only)."""
    L = Lp[line]
    return np.where(closed[line], np.mod(s, L), np.clip(s, 0.0, L))


def _candidates(curves: _Curves, rows, line, closed, Lp, s0, solutions, P, steps, max_slide):
    """(C, n) candidate arcs of every node (units of P_w, unwrapped) and (C, n, 3) their
    points: candidate 0 the traced arcs, then s0 + t (s − s0) for every relaxation s (its
    displacement scaled down per row so that no node of the row slides over ``max_slide``)
    and t = 1/steps, …, 1."""
    ts = np.arange(1, steps + 1) / steps
    capped = []
    for s in solutions:
        d = s - s0
        for r in rows:
            big = np.abs(d[r]).max()
            if big > max_slide:
                d[r] *= max_slide / big
        capped.append(s0 + d)
    solutions = capped
    x = np.stack([s0] + [s0 + t * (s - s0) for s in solutions for t in ts])
    C, n = x.shape  # every candidate read at once
    pos = curves.points(np.tile(line, C), _wrap(x.ravel(), np.tile(line, C), closed, Lp) * P)
    return x, pos.reshape(C, n, 3)


def _nudged(curves: _Curves, line, closed, Lp, s0, x, pos, choice, P, max_slide, nudges):
    """The candidates with ``nudges`` added for the node stage: every node's current arc
    moved by each nudge (a nudge past ``max_slide`` from the traced arc stays put)."""
    if not nudges:
        return x, pos
    n = len(s0)
    base = x[choice, np.arange(n)]
    xn = np.stack([base + d for d in nudges])
    xn = np.where(np.abs(xn - s0) <= max_slide, xn, base)
    k = len(nudges)
    pn = curves.points(np.tile(line, k), _wrap(xn.ravel(), np.tile(line, k), closed, Lp) * P)
    return np.concatenate([x, xn]), np.concatenate([pos, pn.reshape(k, n, 3)])


def _score(rel: np.ndarray, valid: np.ndarray | None = None):
    """(count within 10 %, Σ rel²) over the last axis of relative errors ``rel``."""
    inside = np.abs(rel) <= TOLERANCE
    sq = rel * rel
    if valid is not None:
        inside, sq = inside & valid, np.where(valid, sq, 0.0)
    return inside.sum(axis=-1), sq.sum(axis=-1)


def _better(cnt: np.ndarray, dev: np.ndarray, cur: np.ndarray):
    """Per leading index: the candidate with the most edges within 10 %, then the least Σ rel²,
    and whether it beats candidate ``cur`` (more within, or as many and less Σ rel²)."""
    top = cnt.max(axis=-1, keepdims=True)
    best = np.argmin(np.where(cnt == top, dev, np.inf), axis=-1)
    cb, db = np.take_along_axis(cnt, best[..., None], -1)[..., 0], \
        np.take_along_axis(dev, best[..., None], -1)[..., 0]
    cc, dc = np.take_along_axis(cnt, cur[..., None], -1)[..., 0], \
        np.take_along_axis(dev, cur[..., None], -1)[..., 0]
    return best, (cb > cc) | ((cb == cc) & (dc - db > 1e-12))


def _along_rows(g: KnitGraph, rows, line, closed, Lp, n_edges: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """(on_row (n_edges,) bool, wrap (n_edges,)): which scored edges are course edges along one
    polyline (their length is the arc difference ``|x_b − x_a + wrap|`` in P_w, a closed row's
    closing edge adding the row's length) — the rest are scored by chords."""
    ce = g.course_edges()
    on_row = np.zeros(n_edges, dtype=bool)
    wrap = np.zeros(n_edges)
    if len(ce):
        a, b = ce[:, 0], ce[:, 1]
        last = np.zeros(g.n, dtype=bool)
        last[[r[-1] for r in rows]] = True
        on_row[:len(ce)] = line[a] == line[b]
        wrap[:len(ce)] = np.where(closed[line[a]] & last[a], Lp[line[a]], 0.0)
    return on_row, wrap


def _rel(chord_rel: np.ndarray, xa: np.ndarray, xb: np.ndarray, on_row: np.ndarray,
         wrap: np.ndarray) -> np.ndarray:
    """Relative length errors: course edges along their row (arc difference, P_w units),
    the others by the chords given."""
    return np.where(on_row, _arc_rel(xa, xb, wrap), chord_rel)


def _arc_rel(xa: np.ndarray, xb: np.ndarray, wrap: np.ndarray) -> np.ndarray:
    """Relative length error of course edges along their row (``_rel``'s first branch)."""
    return np.abs(xb - xa + wrap) - 1.0


def _accept_rows(rows, E, target, pos, x, along, choice):
    """Row stage: every row in turn takes, for all its nodes at once, the candidate that is
    best for the edges touching it (others as they are), when it beats its current one;
    passes until none moves. Updates ``choice`` (n,) in place; returns (rows moved, passes).
    A row is scored again only when a row it shares an edge with has moved since (otherwise
    its score, and so its verdict, is the one it had)."""
    n = len(choice)
    row_of = np.empty(n, dtype=np.int64)
    for k, r in enumerate(rows):
        row_of[r] = k
    ra, rb = row_of[E[:, 0]], row_of[E[:, 1]]
    cross = np.nonzero(ra != rb)[0]
    pairs = np.concatenate([np.column_stack([ra, np.arange(len(E))]),
                            np.column_stack([rb[cross], cross])])
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    cut = np.searchsorted(pairs[:, 0], np.arange(len(rows) + 1)).tolist()
    every = np.arange(pos.shape[0])[:, None]
    # per row: its edges split by measure (chords, arcs along the row: ``_rel``), their ends,
    # which ends are its own (read at every candidate), and the rows across its edges
    local = []
    for k in range(len(rows)):
        e = pairs[cut[k]:cut[k + 1], 1]
        arc = along[0][e]
        parts = []
        for by_arc in (False, True):
            es = e[arc == by_arc]
            a, b = E[es, 0], E[es, 1]
            own_a, own_b = row_of[a] == k, row_of[b] == k
            ia, ib = np.where(own_a, every, 0), np.where(own_b, every, 0)
            vals = (x[ia, a], x[ib, b]) if by_arc else (pos[ia, a], pos[ib, b])
            parts.append((a, b, own_a, own_b, *vals))
        back = np.argsort(np.concatenate([np.flatnonzero(~arc), np.flatnonzero(arc)]))
        local.append((parts, target[e[~arc]], along[1][e[arc]], back,
                      np.unique(np.concatenate([row_of[E[e, 0]], row_of[E[e, 1]]])).tolist()))
    cur = np.zeros(len(rows), dtype=np.int64)
    active = [True] * len(rows)
    passes = 0
    while passes < MAX_PASSES:
        passes += 1
        moved = False
        for k in range(len(rows)):
            if not active[k]:
                continue
            active[k] = False
            ((a, b, own_a, own_b, pa, pb), (c, d, own_c, own_d, xc, xd)), tgt, wrap, back, \
                near = local[k]
            # the other rows' ends at their current candidates; this row's at every one
            pa = np.where(own_a[None, :, None], pa, pos[choice[a], a][None])
            pb = np.where(own_b[None, :, None], pb, pos[choice[b], b][None])
            xc = np.where(own_c[None, :], xc, x[choice[c], c][None])
            xd = np.where(own_d[None, :], xd, x[choice[d], d][None])
            rel = np.concatenate([np.linalg.norm(pa - pb, axis=2) / tgt - 1.0,
                                  _arc_rel(xc, xd, wrap)], axis=1)[:, back]
            best, gain = _better(*_score(rel), np.array(cur[k]))
            if gain:
                cur[k] = int(best)
                choice[rows[k]] = cur[k]
                moved = True
                for j in near:
                    if j != k:
                        active[j] = True
        if not moved:
            break
    return int(np.sum(cur > 0)), passes


def _accept_nodes(rows, line, closed, Lp, x, pos, E, target, choice, floors, lower, upper,
                  along):
    """Node stage: every node takes, among its candidates that keep its row order (gaps ≥
    ``floors``) and the open row's ends, the best for its own edges, when it beats its current
    one. Nodes of one colour of a greedy colouring share no edge and no row neighbour, so a
    colour moves at once with exact gains; passes until none moves. Updates ``choice``;
    returns (nodes moved, passes)."""
    n = len(choice)
    start = choice.copy()
    prev, nxt = np.full(n, -1), np.full(n, -1)
    gap_before, gap_after = np.zeros(n), np.zeros(n)
    wrap_before, wrap_after = np.zeros(n), np.zeros(n)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for k, r in enumerate(rows):
        if len(r) < 2:
            continue
        f = floors[k]
        prev[r[1:]], nxt[r[:-1]] = r[:-1], r[1:]
        gap_before[r[1:]], gap_after[r[:-1]] = f[:len(r) - 1], f[:len(r) - 1]
        if closed[line[r[0]]]:  # the closing gap wraps round the loop
            prev[r[0]], nxt[r[-1]] = r[-1], r[0]
            gap_before[r[0]] = gap_after[r[-1]] = f[-1]
            wrap_before[r[0]] = wrap_after[r[-1]] = Lp[line[r[0]]]
        else:
            lo[r[0]], hi[r[-1]] = lower[k], upper[k]
    loops = E[:, 0] == E[:, 1]  # a one-node closed row: its length never changes
    ends = np.concatenate([E[:, 0], E[:, 1]])
    ids = np.tile(np.arange(len(E)), 2)
    keep = ~np.tile(loops, 2)
    ends, ids = ends[keep], ids[keep]
    order = np.lexsort((ids, ends))
    ends, ids = ends[order], ids[order]
    deg = np.bincount(ends, minlength=n)
    D = int(deg.max()) if len(deg) else 0
    slot = np.arange(len(ends)) - np.repeat(np.cumsum(deg) - deg, deg)
    inc = np.full((n, max(D, 1)), -1, dtype=np.int64)
    inc[ends, slot] = ids
    valid = inc >= 0
    other = np.where(valid, np.where(E[inc, 0] == np.arange(n)[:, None], E[inc, 1],
                                     E[inc, 0]), 0)
    tgt = np.where(valid, target[np.maximum(inc, 0)], 1.0)
    e_inc = np.maximum(inc, 0)
    on_row = valid & along[0][e_inc]
    wrap = along[1][e_inc]
    tail = E[e_inc, 0] == np.arange(n)[:, None]  # the node is the edge's first end
    chord = valid & ~on_row
    colour = _colouring(n, other, valid)
    classes = [np.nonzero(colour == c)[0] for c in range(int(colour.max()) + 1)]
    pcur = pos[choice, np.arange(n)]
    xcur = x[choice, np.arange(n)]
    pos_n = np.ascontiguousarray(pos.transpose(1, 0, 2))  # (n, C, 3): a node's rows together
    x_n = np.ascontiguousarray(x.T)  # (n, C)
    active = np.ones(n, dtype=bool)  # nodes whose edges changed since they were last scored
    passes = 0
    while active.any() and passes < MAX_PASSES:
        passes += 1
        for q in classes:
            q = q[active[q]]
            if not len(q):
                continue
            active[q] = False
            xs = x_n[q]  # (m, C)
            ok = (xs >= lo[q, None] - 1e-12) & (xs <= hi[q, None] + 1e-12)
            has_p, has_n = prev[q] >= 0, nxt[q] >= 0
            ok &= ~has_p[:, None] | (xs - (xcur[prev[q]] - wrap_before[q])[:, None]
                                    >= gap_before[q, None] - 1e-12)
            ok &= ~has_n[:, None] | ((xcur[nxt[q]] + wrap_after[q])[:, None] - xs
                                    >= gap_after[q, None] - 1e-12)
            # relative errors (m, C, D), each edge by its own measure (``_rel``): course edges
            # along the row from the arcs, the others by chords (padding 0: masked)
            rel = np.zeros((len(q), xs.shape[1], other.shape[1]))
            mi, di = np.nonzero(chord[q])
            d = pos_n[q[mi]] - pcur[other[q[mi], di]][:, None, :]
            rel[mi, :, di] = (np.sqrt(np.einsum("mck,mck->mc", d, d))
                              / tgt[q[mi], di][:, None] - 1.0)
            mi, di = np.nonzero(on_row[q])
            xq, xo = xs[mi], xcur[other[q[mi], di]][:, None]
            t = tail[q[mi], di][:, None]
            rel[mi, :, di] = _arc_rel(np.where(t, xq, xo), np.where(t, xo, xq),
                                      wrap[q[mi], di][:, None])
            cnt, dev = _score(rel, valid[q][:, None, :])
            best, gain = _better(np.where(ok, cnt, -1), dev, choice[q])
            if gain.any():
                mv, to = q[gain], best[gain]
                choice[mv] = to
                pcur[mv], xcur[mv] = pos[to, mv], x[to, mv]
                active[other[mv][valid[mv]]] = True
    return int(np.sum(choice != start)), passes


def _colouring(n: int, other: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Greedy colouring of the nodes (neighbours through any edge get different colours)."""
    colour = [-1] * n
    nb = [o[v].tolist() for o, v in zip(other, valid, strict=True)]
    for i in range(n):
        used = {colour[j] for j in nb[i]}
        c = 0
        while c in used:
            c += 1
        colour[i] = c
    return np.array(colour, dtype=np.int64)
