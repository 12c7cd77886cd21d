"""Level-set tracing of course and wale stripe forms into a knit graph (paper §4.3).

Conventions: ``planner.mesh.record`` (CCW faces, canonical edges ``i < j``, 1-forms per edge);
periods are lengths. Course rows are the level sets ``α ≡ P_c/4 (mod P_c)`` of the integrated
course form, wales the level sets ``β ≡ P_w/4 (mod P_w)`` of the wale form (planner-math §3).

Choices the paper leaves open, made here:

* **Integration root.** α is integrated from the first vertex of the *start* boundary loop (the
  loop with the lowest mean ``time`` when a time function is given, else loop 0, else vertex
  0; ``prepared.root_vertex``); β from the same vertex. With σ_c|∂M = 0 and tight stripes
  every boundary then sits at α ≡ 0 or P/2, a quarter period from the nearest row.
* **Generic levels.** Each level is nudged by < 1 % of P so that no vertex lies within 1e-4 P
  of it (``texture.choose_level``); a level never passes through a vertex.
* **No virtual vertices.** Edge crossings are computed once per edge, face pieces are chained
  through them (``polylines``), and knit-graph nodes are the course ∩ wale intersections inside
  faces. Course and wale edges join consecutive nodes along each polyline, across triangle
  borders, so nothing needs distance-based merging except the rare node found by both faces of
  an edge, merged when two nodes of the same course and wale polyline are closer than 1e-7 P.
* **Singular faces** use Knöppel's interpolant, traced exactly in polar form (``curves``).
* **Orientation.** Each course polyline is oriented by a length-weighted vote over the faces
  regular in α so that α increases to its left (``N·(d × ∇α) > 0``: counter-clockwise seen
  from the top of a tube, AutoKnit's convention); each wale polyline so that α increases along
  it (up in knitting time). A closed wale is linked round (it makes the row graph cyclic, so
  the check reports it) and counted in ``warnings``.
* **Increases and decreases** come from wale polylines that end at the centre of a wale
  singular face: a wale ending there going up links its last node u to the nearest (3-D
  distance) wale successor of u's row neighbours (then of the next ones out) that still has a
  free col_in slot (a decrease); a wale starting there links the nearest wale predecessor of
  the first node's row neighbours with a free col_out slot to it (an increase). An end
  whose row neighbours have no wale neighbour at all is tried again once the other ends are
  linked (where two or three wales end in one face, those links come from the other ends);
  still none means the first or last row. Course polylines ending at a centre are the
  short-row ends and need no fix-up.
* **Touches.** Where a wale crosses one course row twice in a row and one of the crossings is
  downward, it only touches the row and turns back (near wale singularities): no wale edge is
  made there, and the two sides end as at a singular centre (same fix-up: a decrease into
  the row above and an increase from the row below, or a cast-on in place), so nothing is
  lost and the warning is information. Two upward crossings of one row are a helix and stay
  linked, so the check reports it.
* **Stuck decreases.** Where several wales end side by side (2-3 in one face, or at a cap's
  tip), every wale successor of a wale end's row neighbours can have two wale parents
  already: the end would be a loop with no child inside the fabric (a dead end). Where one
  row down mends it, the decrease moves there at once, while the wales are joined
  (``reroute.lower_decrease``, ``STUCK_ROWS`` = 1: the end leaves its row, which then has
  the one stitch fewer the row above has, and its parents decrease into its row), and the
  ends still without a wale neighbour are tried again; the rest is left to the repair pass
  (``reroute.repair_dead_ends``: shift along the row, deeper lowering, tip). Why the
  lowering first: on the same forms it leaves fewer transfers and passes than the shift,
  whose leaning wales the scheduler pays for in transfers (bunny at F = 1: 1504 → 1470
  transfers, 694 → 680 passes; mitten 905 → 867; a few cases a handful worse, e.g. the BFF
  hemisphere at F = 0.5: 3754 → 3766). Deeper than one row the lowering cascades at a tip
  (a95cf2f's parent lowered up to 6 rows first: the glove at F = 0.5 hit that limit 9 times,
  1731 → 1754 passes), so deeper cases keep the shift first.
* **Lone nodes.** A node with no row links (a course polyline crossed by one wale only, e.g.
  a short arc between a close ±1 pair of course singular faces) that starts or ends its wale
  would be one stitch cast on or bound off by itself (the scheduler's separate cast-on and
  long transfer). It is dropped: the wale then starts (ends) at its next node along the wale,
  which gets the increase (decrease) fix-up or is cast on in place, as any wale start.
  Lone nodes inside a wale (between two wale links) stay: a one-stitch row knitted in turn.
* **Faces singular in both forms.** All course and wale curves of such a face meet at its
  centre: a short row ends there where a wale ends or starts. Both are traced as elsewhere
  (the node at the centre, when the two curves' shared end point is found, is the short
  row's end and the wale's end), so the warning is information, not a loss.
* **Slot order.** Where a node has two col_in or two col_out, slot 0 is the one earlier along
  the row direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.knitgraph.check import earlier_along_rows
from planner.knitgraph.graph import NONE, KnitGraph, order_places
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.text import plural
from planner.trace.arclength import PieceLengths, along, flat_arcs, piece_lengths
from planner.trace.curves import Piece, PieceArrays, edge_crossings, piece_arrays
from planner.trace.joins import WaleJoins, join_wale_end
from planner.trace.joins import link_wale as link_wale  # re-exported: tests and callers
from planner.trace.polylines import Chains, FlatParts, Polyline, chain_arrays, chains_of
from planner.trace.prepared import PreparedMesh, prepare_mesh, root_vertex
from planner.trace.reroute import lower_decrease, repair_dead_ends
from planner.trace.texture import StripeTexture, TraceError, integrate, lifted_values
from planner.trace.tolerances import (
    CLEAR_MARGIN,
    MERGE_TOL,
    PARALLEL_DET,
    SEGMENT_SLACK,
    SIGN_TIE,
)

TOUCH = -2  # a wale end made by splitting where the wale touches a row
STUCK_ROWS = 1  # rows a stuck decrease moves down while the wales are joined (deeper: reroute)


@dataclass
class TraceResult:
    graph: KnitGraph
    node_faces: np.ndarray  # (n,) face holding each node
    node_bary: np.ndarray  # (n, 3) barycentric coordinates in that face
    course: StripeTexture
    wale: StripeTexture
    course_singular: np.ndarray  # (s,) faces with k_c ≠ 0
    wale_singular: np.ndarray  # (s,) faces with k_w ≠ 0
    row_ends: list[tuple[int, int]]  # per graph row: (birth face, death face), −1 for none
    course_polylines: int
    wale_polylines: int
    increases: int
    decreases: int
    warnings: list[str] = field(default_factory=list)
    course_arc: np.ndarray | None = None  # (n,) arc length of each node along its course line
    wale_arc: np.ndarray | None = None  # (n,) ... along its wale polyline
    node_course_line: np.ndarray | None = None  # (n,) course polyline of each node
    node_wale_line: np.ndarray | None = None  # (n,) wale polyline of each node
    course_line_lengths: np.ndarray | None = None
    wale_line_lengths: np.ndarray | None = None
    course_line_closed: np.ndarray | None = None
    wale_line_closed: np.ndarray | None = None
    # the course level curves as traced, for callers that follow the course polylines
    # (``relax``): the face pieces, and the parts of every course polyline as chained before
    # orientation (line ids as in ``node_course_line``; None: rebuild them from ``course``)
    course_pieces: PieceArrays | None = None
    course_chains: FlatParts | None = None

    def surface_lengths(self) -> tuple[np.ndarray, np.ndarray]:
        """(course, wale) edge lengths along the surface, in the order of
        ``graph.course_edges()`` / ``graph.wale_edges()`` (``arclength``). A wale edge whose
        ends lie on different wale polylines (the link of an increase or decrease) keeps its
        3-D chord."""
        g = self.graph
        ce, we = g.course_edges(), g.wale_edges()
        lc = along(self.course_arc, self.node_course_line, self.course_line_lengths,
                   self.course_line_closed, ce)
        lw = along(self.wale_arc, self.node_wale_line, self.wale_line_lengths,
                   self.wale_line_closed, we)
        chord = np.linalg.norm(g.positions[we[:, 1]] - g.positions[we[:, 0]], axis=1) \
            if len(we) else np.zeros(0)
        return lc, np.where(np.isnan(lw), chord, lw)


@dataclass
class WaleLevels:
    """The wale form's texture, face pieces and polylines: they do not depend on the course
    form, so a caller that re-traces with new courses only (S2's helix loop) computes them
    once (``wale_levels``) and passes them to ``trace_knitgraph``."""

    sigma_w: np.ndarray
    texture: StripeTexture
    pieces: list[Piece]
    lines: list[Polyline]
    piece_arrays: PieceArrays | None = None  # ``pieces`` as flat arrays (None: made from them)
    chains: Chains | None = None  # ``lines`` as arrays (None: made from them)
    # of ``piece_arrays`` (None: computed per trace): 3-D end − start of every piece, and
    # the arc lengths inside the pieces
    directions: np.ndarray | None = None
    lengths: PieceLengths | None = None


def wale_levels(mesh: Mesh, sigma_w: np.ndarray, period_w: float,
                time: np.ndarray | None = None, prepared: PreparedMesh | None = None
                ) -> WaleLevels:
    """The ``WaleLevels`` of ``sigma_w``; ``prepared``: ``prepare_mesh(mesh, time)`` when the
    caller has it already (checked)."""
    tex_w, pw, chains, directions, lengths = _wale_arrays(
        mesh, sigma_w, period_w, _prepared(mesh, time, prepared))
    return WaleLevels(np.array(sigma_w, dtype=float), tex_w, pw.to_list(), chains.polylines(),
                      pw, chains, directions, lengths)


def _wale_arrays(mesh: Mesh, sigma_w: np.ndarray, period_w: float, prep: PreparedMesh
                 ) -> tuple[StripeTexture, PieceArrays, Chains, np.ndarray, PieceLengths]:
    """What the trace uses of the wale levels (``WaleLevels`` but its list forms)."""
    tex_w = integrate(mesh, sigma_w, period_w, period_w / 4.0, prep.root, "wale form",
                      prep.tree, prep.d1)
    xw = edge_crossings(mesh, tex_w)
    pw = piece_arrays(mesh, tex_w, xw)
    return (tex_w, pw, chain_arrays(pw.face, pw.ends, len(xw.t)),
            _piece_directions(pw, prep.corners)[0], piece_lengths(prep.corners, pw))


def _prepared(mesh: Mesh, time: np.ndarray | None, prepared: PreparedMesh | None
              ) -> PreparedMesh:
    if prepared is None:
        return prepare_mesh(mesh, time)
    prepared.check(mesh, root_vertex(mesh, time))
    return prepared


def trace_knitgraph(mesh: Mesh, sigma_c: np.ndarray, sigma_w: np.ndarray, period_c: float,
                    period_w: float, time: np.ndarray | None = None,
                    progress: Progress = no_progress,
                    wale: WaleLevels | None = None,
                    prepared: PreparedMesh | None = None) -> TraceResult:
    """Trace the knit graph of the stripe forms ``sigma_c`` (courses) and ``sigma_w`` (wales).
    ``wale``: the precomputed ``wale_levels`` of this ``sigma_w`` (checked), else computed;
    ``prepared``: ``prepare_mesh(mesh, time)`` (checked), else made here."""
    prep = _prepared(mesh, time, prepared)
    root = prep.root
    progress("trace", 0.0, f"integrating forms from vertex {root}")
    tex_c = integrate(mesh, sigma_c, period_c, period_c / 4.0, root, "course form", prep.tree,
                      prep.d1)
    if wale is None:  # (the list forms of ``wale_levels`` are not needed here)
        tex_w, pw, cw, w_dirs, w_lengths = _wale_arrays(mesh, sigma_w, period_w, prep)
    elif (wale.texture.period != period_w or wale.texture.root != root
          or not np.array_equal(wale.sigma_w, sigma_w)):
        raise TraceError("the precomputed wale levels belong to another wale form, period or "
                         "root vertex")
    else:
        tex_w = wale.texture
        pw = wale.piece_arrays
        if pw is None or len(pw) != len(wale.pieces):
            pw = PieceArrays.from_list(wale.pieces)
        cached = pw is wale.piece_arrays  # the wale's own arrays: their derived arrays hold
        w_dirs, w_lengths = (wale.directions, wale.lengths) if cached else (None, None)
        # the wale lines as arrays: orienting them below makes new arrays, so the cached
        # wale levels stay as they are
        cw = wale.chains if wale.chains is not None else chains_of(wale.lines)
    both = np.nonzero((tex_c.face_k != 0) & (tex_w.face_k != 0))[0]
    warnings = []
    if len(both):
        warnings.append(f"{plural(len(both), 'face')} singular in both forms (e.g. face "
                        f"{both[0]}): a short row ends where a wale ends or starts (traced as "
                        "both)")
    progress("trace", 0.2, "level curves")
    xc = edge_crossings(mesh, tex_c)
    pc = piece_arrays(mesh, tex_c, xc)
    cc = chain_arrays(pc.face, pc.ends, len(xc.t))
    chains_c = cc.flat  # _orient returns new parts: these stay as chained
    normals = prep.normals
    grad = prep.gradients(lifted_values(tex_c, mesh)[:, :3])
    regular = tex_c.face_k == 0
    x = prep.corners
    dc, fc_ = _piece_directions(pc, x)
    score_c = np.einsum("ij,ij->i", normals[fc_], np.cross(dc, grad[fc_])) * regular[fc_]
    dw, fw_ = (w_dirs, pw.face) if w_dirs is not None else _piece_directions(pw, x)
    score_w = np.einsum("ij,ij->i", dw, grad[fw_]) * regular[fw_]
    cc = _orient(cc, score_c)
    cw = _orient(cw, score_w)
    fc, fw = cc.flat, cw.flat
    closed_wales = int(cw.closed.sum())
    if closed_wales:
        warnings.append(f"{plural(closed_wales, 'closed wale')}: the wale field winds around "
                        "itself")
    progress("trace", 0.5, f"{len(cc)} course and {len(cw)} wale polylines; placing nodes")
    nodes = _nodes(x, pc, pw, fc, fw, min(period_c, period_w) * MERGE_TOL, grad)
    graph, rows, keep, n_inc, n_dec, w = _assemble(mesh, nodes, cc, cw)
    warnings += w
    nodes = {k: v[keep] for k, v in nodes.items()}
    faces, bary = nodes["face"], nodes["bary"]
    row_of = order_places(graph.n, *rows)[0]
    row_ends = [(-1, -1)] * (int(row_of.max()) + 1 if graph.n else 0)
    if graph.n:  # each row takes the ends of the course polyline of its last node
        last = np.full(len(row_ends), -1, dtype=np.int64)
        np.maximum.at(last, row_of, np.arange(graph.n))
        born, dies = cc.start_face.tolist(), cc.end_face.tolist()
        for r, li in enumerate(nodes["cpoly"][last].tolist()):
            row_ends[r] = (born[li], dies[li])
    if time is not None:
        t = np.asarray(time, dtype=float)
        pos_t = np.einsum("ij,ij->i", bary, t[mesh.faces[faces]]) if graph.n else np.zeros(0)
        we = graph.wale_edges()
        down = int(np.sum(pos_t[we[:, 1]] < pos_t[we[:, 0]])) if len(we) else 0
        if down:
            warnings.append(f"{down} of {len(we)} wale edges go down in time")
    arc_c, len_c = flat_arcs(x, pc, fc, nodes["cpoly"], nodes["cpar"])
    arc_w, len_w = flat_arcs(x, pw, fw, nodes["wpoly"], nodes["wpar"], w_lengths)
    progress("trace", 1.0, f"{graph.n} nodes")
    return TraceResult(graph, faces, bary, tex_c, tex_w, np.nonzero(tex_c.face_k)[0],
                       np.nonzero(tex_w.face_k)[0], row_ends, len(cc), len(cw), n_inc, n_dec,
                       warnings, arc_c, arc_w, nodes["cpoly"], nodes["wpoly"], len_c, len_w,
                       cc.closed.copy(), cw.closed.copy(), pc, chains_c)


def _piece_directions(pieces: PieceArrays, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(end − start in 3-D (p, 3), face (p,)) of every piece, for the orientation votes."""
    if not len(pieces):
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    b0 = pieces.bary[pieces.start[:-1]]
    b1 = pieces.bary[pieces.start[1:] - 1]
    return np.einsum("pi,pij->pj", b1 - b0, x[pieces.face]), pieces.face


def _orient(lines: Chains, score: np.ndarray) -> Chains:
    """The lines with every polyline reversed whose vote Σ ±score (− for a reversed part) is
    negative. The per-line sums add the parts in walking order, as a plain loop would
    (``np.bincount`` accumulates in input order); near-ties are re-summed in Python."""
    if not len(lines):
        return lines
    flat = lines.flat
    terms = np.where(flat.rev, -score[flat.piece], score[flat.piece])
    total = np.bincount(flat.line, weights=terms, minlength=len(lines))
    size = np.bincount(flat.line, weights=np.abs(terms), minlength=len(lines))
    begin = np.cumsum(flat.counts) - flat.counts
    for li in np.flatnonzero(np.abs(total) <= SIGN_TIE * size).tolist():
        at = slice(int(begin[li]), int(begin[li] + flat.counts[li]))
        total[li] = sum(-score[p] if r else score[p] for p, r in
                        zip(flat.piece[at].tolist(), flat.rev[at].tolist(), strict=True))
    return lines.reversed(total < 0)


def _piece_params(flat: FlatParts, n_pieces: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(polyline (−1 for none), place k as a float, reversed) of every piece."""
    poly = np.full(n_pieces, -1, dtype=np.int64)
    pos = np.zeros(n_pieces)
    rev = np.zeros(n_pieces, dtype=bool)
    poly[flat.piece], pos[flat.piece], rev[flat.piece] = flat.line, flat.k, flat.rev
    return poly, pos, rev


CHUNK = 200_000  # segment pairs intersected at once (bounds the memory of _nodes)


def _piece_pairs(pc: PieceArrays, pw: PieceArrays) -> tuple[np.ndarray, np.ndarray]:
    """Every (course piece i, wale piece j) in one face, ordered by i, then j."""
    ow = np.argsort(pw.face, kind="stable")
    wf = pw.face[ow]
    lo = np.searchsorted(wf, pc.face, side="left")
    cnt = np.searchsorted(wf, pc.face, side="right") - lo
    pi = np.repeat(np.arange(len(pc), dtype=np.int64), cnt)
    ramp = np.arange(len(pi)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return pi, ow[np.repeat(lo, cnt) + ramp]


def _segment_pair_hits(pc: PieceArrays, pw: PieceArrays, pi: np.ndarray, pj: np.ndarray,
                       planar: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """Intersections of the segments of course piece pi[m] with those of wale piece pj[m]
    (in barycentric coordinates 1 and 2), every segment pair (sa, sb) in row-major order
    within each piece pair: (pair m, sa, u, sb, v) of each hit, u and v clipped to [0, 1].
    ``planar``: ``_planar(pc)`` and ``_planar(pw)``, (points, steps to the next point) each."""
    na = pc.counts[pi] - 1
    nb = pw.counts[pj] - 1
    per = na * nb
    m = np.repeat(np.arange(len(pi), dtype=np.int64), per)
    r = np.arange(len(m)) - np.repeat(np.cumsum(per) - per, per)
    sa, sb = r // nb[m], r % nb[m]
    ca, cd, wa, wd = planar
    ia, ib = pc.start[pi[m]] + sa, pw.start[pj[m]] + sb
    a0, r2, b0, q2 = ca[ia], cd[ia], wa[ib], wd[ib]
    qp = b0 - a0
    den = r2[:, 0] * q2[:, 1] - r2[:, 1] * q2[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (qp[:, 0] * q2[:, 1] - qp[:, 1] * q2[:, 0]) / den
        v = (qp[:, 0] * r2[:, 1] - qp[:, 1] * r2[:, 0]) / den
    eps, flat = SEGMENT_SLACK, PARALLEL_DET
    ok = (np.abs(den) > flat) & (u >= -eps) & (u <= 1 + eps) & (v >= -eps) & (v <= 1 + eps)
    h = np.flatnonzero(ok)
    return m[h], sa[h], np.clip(u[h], 0, 1), sb[h], np.clip(v[h], 0, 1)


def _planar(pieces: PieceArrays) -> tuple[np.ndarray, np.ndarray]:
    """(barycentric coordinates 1 and 2 of every point (N, 2), the step from each point to
    the next (N − 1, 2)): the segments' starts and directions, made once per trace, not
    gathered twice and subtracted per segment pair (the same differences)."""
    b = np.ascontiguousarray(pieces.bary[:, 1:])
    return b, b[1:] - b[:-1]


def _nodes(x: np.ndarray, pc: PieceArrays, pw: PieceArrays, fc: FlatParts, fw: FlatParts,
           tol: float, grad: np.ndarray) -> dict[str, np.ndarray]:
    """Course ∩ wale points, in the order: hits of two straight pieces (by course piece, then
    wale piece), then the hits involving a curved piece (same order, then by segments).
    ``up`` says whether the wale, walked in its direction, crosses the course level upward
    (along ∇α of the face) at the node."""
    cpoly, cpos, crev = _piece_params(fc, len(pc))
    wpoly, wpos, wrev = _piece_params(fw, len(pw))
    pi, pj = _piece_pairs(pc, pw)
    per = (pc.counts[pi] - 1) * (pw.counts[pj] - 1)
    cuts = [0]  # chunks of piece pairs with at most about CHUNK segment pairs each
    acc = np.cumsum(per)
    while cuts[-1] < len(pi):
        base = acc[cuts[-1] - 1] if cuts[-1] else 0
        cuts.append(max(cuts[-1] + 1, int(np.searchsorted(acc, base + CHUNK, side="right"))))
    planar = _planar(pc) + _planar(pw)
    parts = [_segment_pair_hits(pc, pw, pi[a:b], pj[a:b], planar)
             for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    offs = np.array(cuts[:-1], dtype=np.int64)
    m = np.concatenate([p[0] + o for p, o in zip(parts, offs, strict=True)]) if parts else \
        np.zeros(0, dtype=np.int64)
    sa, u, sb, v = (np.concatenate([p[q] for p in parts]) if parts else np.zeros(0)
                    for q in (1, 2, 3, 4))
    sa, sb = sa.astype(np.int64), sb.astype(np.int64)
    i, j = pi[m], pj[m]
    curved = (pc.counts[i] != 2) | (pw.counts[j] != 2)
    o = np.argsort(curved, kind="stable")
    i, j, sa, u, sb, v = i[o], j[o], sa[o], u[o], sb[o], v[o]
    a0 = pc.bary[pc.start[i] + sa]
    a1 = pc.bary[pc.start[i] + sa + 1]
    bpt = a0 + u[:, None] * (a1 - a0)
    uc = (sa + u) / (pc.counts[i] - 1)  # fractions of the whole pieces
    uw = (sb + v) / (pw.counts[j] - 1)
    tc = cpos[i] + np.where(crev[i], 1.0 - uc, uc)
    tw = wpos[j] + np.where(wrev[j], 1.0 - uw, uw)
    wd = (pw.bary[pw.start[j] + sb + 1] - pw.bary[pw.start[j] + sb]) \
        * np.where(wrev[j], -1.0, 1.0)[:, None]
    face = pc.face[i]
    pos3 = np.einsum("pi,pij->pj", bpt, x[face]) if len(face) else np.zeros((0, 3))
    kept = _merge_close(cpoly[i], wpoly[j], pos3, tol)
    face, wd = face[kept], wd[kept]
    w3 = np.einsum("pi,pij->pj", wd, x[face])
    val = np.einsum("pj,pj->p", w3, grad[face])
    size = np.einsum("pj,pj->p", np.einsum("pi,pij->pj", np.abs(wd), np.abs(x[face])),
                     np.abs(grad[face]))
    for q in np.flatnonzero(np.abs(val) <= SIGN_TIE * size).tolist():  # near 0: as a loop would
        val[q] = float(wd[q] @ x[face[q]] @ grad[face[q]])
    return {
        "face": face, "bary": bpt[kept].reshape(-1, 3), "pos": pos3[kept].reshape(-1, 3),
        "cpoly": cpoly[i][kept], "cpar": tc[kept], "wpoly": wpoly[j][kept],
        "wpar": tw[kept], "up": val > 0,
    }


def _merge_close(cpoly: np.ndarray, wpoly: np.ndarray, pos: np.ndarray, tol: float
                 ) -> np.ndarray:
    """Ids of the points kept: a point is dropped when an earlier kept point of the same
    course and wale polyline lies closer than tol (the node found by both faces of an edge)."""
    keep = np.ones(len(cpoly), dtype=bool)
    if not len(cpoly):
        return np.flatnonzero(keep)
    key = cpoly * (int(wpoly.max()) + 1) + wpoly
    o = np.argsort(key, kind="stable")
    ks = key[o]
    dup = np.zeros(len(ks), dtype=bool)
    dup[1:] = ks[1:] == ks[:-1]
    dup[:-1] |= dup[1:]
    ids = np.sort(o[dup]).tolist()  # only points sharing their pair of polylines
    xyz = dict(zip(ids, pos[ids].tolist(), strict=True))
    lo, hi = tol * (1.0 - CLEAR_MARGIN), tol * (1.0 + CLEAR_MARGIN)

    def close(k: int, q: int) -> bool:
        # plain floats where the distance is clearly below or above tol (they differ from
        # np.linalg.norm by a few ulps at most); the norm itself decides the rest
        d = math.dist(xyz[k], xyz[q])
        if d < lo or d > hi:
            return d < lo
        return bool(np.linalg.norm(pos[k] - pos[q]) < tol)

    seen: dict[int, list[int]] = {}
    for k, kk in zip(ids, key[ids].tolist(), strict=True):
        same = seen.setdefault(kk, [])
        if any(close(k, q) for q in same):
            keep[k] = False
        else:
            same.append(k)
    return np.flatnonzero(keep)


def _assemble(mesh: Mesh, nodes: dict[str, np.ndarray], lc: Chains, lw: Chains):
    n = len(nodes["face"])
    g = KnitGraph(nodes["pos"], np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    warnings: list[str] = []
    cpoly, wpoly = nodes["cpoly"], nodes["wpoly"]
    # course rows: consecutive nodes along each course polyline, round a closed one
    a, b = _consecutive(cpoly, nodes["cpar"], lc.closed)
    g.row_out[a], g.row_in[b] = b, a
    # wales: the same along each wale polyline, except where an open wale touches a row
    closed_w = lw.closed
    a, b = _consecutive(wpoly, nodes["wpar"], closed_w)
    # split where two consecutive nodes lie on one course polyline and the wale crosses it
    # downward at one of them: the wale only touches that row and turns back, so it gives
    # no wale edge there; each side then ends like a wale at a singular centre (TOUCH) and
    # gets the increase/decrease fix-up below. (Two upward crossings of one row are a
    # helix and stay linked, so the check reports them.) A closed wale is linked round as it
    # is: the row graph turns cyclic and the check says so.
    touch = (~closed_w[wpoly[a]] & (cpoly[a] == cpoly[b])
             & ~(nodes["up"][a] & nodes["up"][b])) if len(a) else np.zeros(0, dtype=bool)
    link = ~touch
    g.col_out[a[link], 0] = b[link]
    g.col_in[b[link], 0] = a[link]
    touches = int(touch.sum())
    # (first node, last node, face where the wale is born (or −1), face where it dies)
    order = np.lexsort((nodes["wpar"], wpoly))
    lo = np.searchsorted(wpoly[order], np.arange(len(lw)), side="left").tolist()
    hi = np.searchsorted(wpoly[order], np.arange(len(lw)), side="right").tolist()
    splits: dict[int, list[int]] = {}
    for s in b[touch].tolist():  # a segment starts at the node after each touch
        splits.setdefault(int(wpoly[s]), []).append(s)
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    ordl = order.tolist()
    wale_ends: list[tuple[int, int, int, int]] = []
    for li, (shut, start, end) in enumerate(zip(closed_w.tolist(), lw.start_face.tolist(),
                                                lw.end_face.tolist(), strict=True)):
        if shut or lo[li] == hi[li]:
            continue
        cut = [lo[li]] + sorted(int(rank[s]) for s in splits.get(li, [])) + [hi[li]]
        for k in range(len(cut) - 1):
            born = start if k == 0 else TOUCH
            dies = end if k == len(cut) - 2 else TOUCH
            wale_ends.append((ordl[cut[k]], ordl[cut[k + 1] - 1], born, dies))
    if touches:
        warnings.append(f"{plural(touches, 'wale')} touch a row and turn back (split there: the "
                        "side ending there decreases into the row above, the side starting "
                        "there increases from the row below or is cast on in place)")
    wale_ends, dropped = _trim_lone(g, wale_ends)
    todo: list[tuple[int, bool, int]] = []  # (node, up, face): a decrease, then an increase
    for first, last, born, dies in wale_ends:
        if dies != -1:  # wale dies at a centre going up: a decrease above ``last``
            todo.append((last, True, dies))
        if born != -1:  # wale born at a centre: an increase below ``first``
            todo.append((first, False, born))
    while todo:  # ends with no wale neighbour yet are tried again once others are linked
        joins = WaleJoins(g)  # (copies taken again: a lowering below changes g)
        gone = set(dropped)
        todo = [t for t in todo if t[0] not in gone]
        stuck: list[int] = []  # decreases with every slot above taken
        size = len(todo)
        while todo:
            again = []
            for u, up, face in todo:
                done = joins.join(u, up)
                if done == 0:
                    again.append((u, up, face))
                elif done == -1 and up:
                    stuck.append(u)
                elif done == -1:
                    warnings.append(f"wale born {_where(face)}: no node to increase from "
                                    "(cast on in place)")
            todo, left = (again if len(again) < len(todo) else []), again
        for u in stuck:  # a decrease that one row down mends moves there now
            low = lower_decrease(g, u, join_wale_end, STUCK_ROWS) if (g.col_out[u] == NONE).all() \
                else None
            if low is not None:
                warnings.append(low.line(f"in face {int(nodes['face'][u])}",
                                         " as the wales were joined"))
                dropped += low.dropped
        todo = left if len(left) < size else []  # lowering links new wale neighbours
    fix = repair_dead_ends(g, join_wale_end, lambda u: f"in face {int(nodes['face'][u])}")
    warnings += fix.lines
    keep = np.ones(n, dtype=bool)
    keep[dropped] = False
    keep[fix.dropped] = False
    g = compact_graph(g, keep)
    rows = order_slots(g)
    # counted on the graph itself (a node with two wale children / parents), as the knit check
    # counts them: a running tally through joins, lowerings and repairs missed a cancelled
    # increase once
    n_inc = int(((g.col_out != NONE).sum(axis=1) == 2).sum())
    n_dec = int(((g.col_in != NONE).sum(axis=1) == 2).sum())
    return g, rows, keep, n_inc, n_dec, warnings


def _trim_lone(g: KnitGraph, wale_ends: list[tuple[int, int, int, int]]
               ) -> tuple[list[tuple[int, int, int, int]], list[int]]:
    """Drop the lone nodes at the ends of wale segments: a node with no row links (its course
    polyline crosses no other wale: a one-stitch row, e.g. a short course arc between a close
    ±1 pair of course singular faces) that starts or ends its wale. It would be one stitch cast
    on (or bound off) by itself; without it the next node along the wale starts (ends) the
    segment instead, with the same birth (death) face, so it gets the increase (decrease)
    fix-up or is cast on in place. Returns the trimmed segments and the dropped node ids;
    their wale links are cut here (before any fix-up links them)."""
    alone = ((g.row_in == NONE) & (g.row_out == NONE)).tolist()
    out: list[tuple[int, int, int, int]] = []
    dropped: list[int] = []
    for first, last, born, dies in wale_ends:
        while alone[first] and first != last:
            dropped.append(first)
            first = _cut_wale(g, first, up=True)
        while alone[last] and first != last:
            dropped.append(last)
            last = _cut_wale(g, last, up=False)
        if alone[first]:  # the whole segment is one lone node
            dropped.append(first)
            continue
        out.append((first, last, born, dies))
    return out, dropped


def _cut_wale(g: KnitGraph, u: int, up: bool) -> int:
    """Cut the wale link of u (one at most, before the fix-ups) to its successor (``up``) or
    predecessor; returns that node."""
    a, b = (g.col_out, g.col_in) if up else (g.col_in, g.col_out)
    v = int(a[u, 0])
    a[u, 0] = NONE
    b[v, 0] = NONE
    return v


def compact_graph(g: KnitGraph, keep: np.ndarray) -> KnitGraph:
    """The graph of the kept nodes, renumbered in order (links to dropped nodes are cut)."""
    if keep.all():
        return g
    links = np.concatenate([g.row_in, g.row_out, g.col_in.ravel(), g.col_out.ravel()])
    if (~keep[links[links != NONE]]).any():
        raise TraceError("internal: a dropped node is still linked")
    new = np.full(g.n + 1, NONE, dtype=np.int64)  # new[NONE] = NONE through index −1
    new[:-1][keep] = np.arange(int(keep.sum()))
    return KnitGraph(g.positions[keep], new[g.row_in[keep]], new[g.row_out[keep]],
                     new[g.col_in[keep]], new[g.col_out[keep]])


def _consecutive(poly: np.ndarray, par: np.ndarray, closed: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(a, b): every pair of consecutive nodes along their polyline (sorted by ``par``, ties
    by id), then the closing pair (last, first) of each closed polyline with ≥ 2 nodes. Each
    node is an ``a`` and a ``b`` at most once, so the pairs can be linked in any order."""
    order = np.lexsort((par, poly))
    ps = poly[order]
    same = ps[1:] == ps[:-1]
    a, b = order[:-1][same], order[1:][same]
    if not len(order):
        return a, b
    first = np.ones(len(order), dtype=bool)
    first[1:] = ~same
    last = np.ones(len(order), dtype=bool)
    last[:-1] = ~same
    fi, la = order[first], order[last]
    wrap = closed[poly[fi]] & (fi != la)
    return np.concatenate([a, la[wrap]]), np.concatenate([b, fi[wrap]])


def _where(face: int) -> str:
    return "where it touches a row" if face == TOUCH else f"in face {face}"


def order_slots(g: KnitGraph) -> tuple[np.ndarray, np.ndarray]:
    """Put the earlier node along the row in slot 0; returns ``g.row_order()``."""
    order, lengths = g.row_order()
    _, pos = order_places(g.n, order, lengths)
    for arr in (g.col_out, g.col_in):  # each swap changes its own pair only: all at once
        i = np.flatnonzero((arr != NONE).all(axis=1))
        swap = i[~earlier_along_rows(g, arr[i, 0], arr[i, 1], pos)]
        arr[swap] = arr[swap][:, ::-1]
    return order, lengths
