"""The course polylines of a trace as segment tables, and which of them each node lies on
(step one of ``planner.trace.relax``; its module docstring states the conventions).

Conventions: a polyline's arc ``s`` runs from 0 to its length ``L`` in model units, measured
by chords of each face piece's points (as ``planner.trace.arclength``). The tables keep the
rebuilt polylines' own walking direction; ``flip`` marks the polylines the tracer walks the
other way, whose tracer arc is ``L − s``. ``points`` / ``at`` take the tracer's arc,
``points_rebuilt`` / ``at_rebuilt`` the rebuilt one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.curves import edge_crossings, piece_arrays
from planner.trace.polylines import chain_flat
from planner.trace.relax_params import RelaxError
from planner.trace.tolerances import DIVISOR_FLOOR, LENGTH_RTOL, MATCH_TOL
from planner.trace.tracer import TraceResult


@dataclass(frozen=True)
class CoursePolylines:
    """Segments of all course polylines in walking order, concatenated polyline by polyline.

    Indexed by segment (S rows) or by polyline (L rows); lengths and arcs in model units."""

    face: np.ndarray  # (S,) face of each segment
    b0: np.ndarray  # (S, 3) barycentric start
    b1: np.ndarray  # (S, 3) barycentric end
    p0: np.ndarray  # (S, 3) 3-D start
    p1: np.ndarray  # (S, 3) 3-D end
    start: np.ndarray  # (S,) arc where the segment starts, along its polyline
    length: np.ndarray  # (S,) segment length
    first: np.ndarray  # (L + 1,) first segment of each polyline (and the end of the last)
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
        tan = d / np.maximum(np.linalg.norm(d, axis=1), DIVISOR_FLOOR)[:, None]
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
        return j, np.clip((s - self.start[j]) / np.maximum(self.length[j], DIVISOR_FLOOR),
                          0.0, 1.0)


def course_polylines(mesh: Mesh, trace: TraceResult) -> CoursePolylines:
    """The course polylines as segment tables (``flip`` all False): from the pieces and chains
    the tracer kept (``TraceResult.course_pieces`` / ``course_chains``), else rebuilt from
    ``trace.course`` with the tracer's own functions (the same arrays either way)."""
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
    return CoursePolylines(
        face=np.repeat(faces, segs_per_part), b0=allb[i0], b1=allb[i0 + 1], p0=allp[i0],
        p1=allp[i0 + 1], start=start, length=seg_len, first=first, total=total, base=base,
        closed=closed, flip=np.zeros(len(closed), dtype=bool),
        gstart=start + base[np.repeat(np.arange(len(total)), np.diff(first))])


def node_polylines(curves: CoursePolylines, trace: TraceResult, period_w: float
                   ) -> tuple[CoursePolylines, np.ndarray]:
    """(``curves`` with ``flip`` set, (n,) rebuilt polyline of every node): each traced
    polyline matched to a rebuilt one, then each rebuilt one read in the direction that puts
    its nodes where the tracer put them. Raises ``RelaxError`` when a node lies further than
    ``MATCH_TOL`` × ``period_w`` from its polyline or the two sets of polylines disagree."""
    line = _match(curves, trace, period_w)
    return replace(curves, flip=_flip(curves, trace, line, period_w)), line


def _match(curves: CoursePolylines, trace: TraceResult, P: float) -> np.ndarray:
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
                    / np.maximum(np.einsum("ij,ij->i", d, d), DIVISOR_FLOOR), 0.0, 1.0)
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
            curves.total[m], np.asarray(trace.course_line_lengths)[used], rtol=LENGTH_RTOL,
            atol=LENGTH_RTOL * P):
        raise RelaxError("relax: the rebuilt course polylines differ in length from the trace")
    return mapping[tline]


def _flip(curves: CoursePolylines, trace: TraceResult, line: np.ndarray, P: float
          ) -> np.ndarray:
    """(L,) bool: the tracer may have reversed a polyline (its arc is then L − the rebuilt
    arc); pick, per polyline, the reading that puts the nodes where they are."""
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
    return flip
