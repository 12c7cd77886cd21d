"""Level-set tracing of course and wale stripe forms into a knit graph (paper §4.3).

Conventions: ``planner.mesh.record`` (CCW faces, canonical edges ``i < j``, 1-forms per edge);
periods are lengths. Course rows are the level sets ``α ≡ P_c/4 (mod P_c)`` of the integrated
course form, wales the level sets ``β ≡ P_w/4 (mod P_w)`` of the wale form (planner-math §3).

Choices the paper leaves open, made here:

* **Integration root.** α is integrated from the first vertex of the *start* boundary loop (the
  loop with the lowest mean ``time`` when a time function is given, else loop 0, else vertex
  0); β from the same vertex. With σ_c|∂M = 0 and tight stripes every boundary then sits at
  α ≡ 0 or P/2, a quarter period from the nearest row.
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
  the first node's row neighbours with a free col_out slot to it (an increase). Course
  polylines ending at a centre are the short-row ends and need no fix-up.
* **Touches.** Where a wale crosses one course row twice in a row and one of the crossings is
  downward, it only touches the row and turns back (near wale singularities): no wale edge is
  made there, and the two sides end as at a singular centre (same fix-up). Two upward
  crossings of one row are a helix and stay linked, so the check reports it.
* **Slot order.** Where a node has two col_in or two col_out, slot 0 is the one earlier along
  the row direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.dec import face_normals
from planner.knitgraph.check import earlier_along_row
from planner.knitgraph.graph import NONE, KnitGraph
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.trace.arclength import along, node_arcs
from planner.trace.curves import Piece, edge_crossings, face_pieces
from planner.trace.polylines import Polyline, chain_pieces
from planner.trace.texture import StripeTexture, TraceError, integrate, lifted_values

MERGE_TOL = 1e-7  # × min(P_c, P_w)
TOUCH = -2  # a wale end made by splitting where the wale touches a row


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


def wale_levels(mesh: Mesh, sigma_w: np.ndarray, period_w: float,
                time: np.ndarray | None = None) -> WaleLevels:
    tex_w = integrate(mesh, sigma_w, period_w, period_w / 4.0, _root_vertex(mesh, time),
                      "wale form")
    xw = edge_crossings(mesh, tex_w)
    pw = face_pieces(mesh, tex_w, xw)
    return WaleLevels(np.array(sigma_w, dtype=float), tex_w, pw, chain_pieces(pw, len(xw.t)))


def trace_knitgraph(mesh: Mesh, sigma_c: np.ndarray, sigma_w: np.ndarray, period_c: float,
                    period_w: float, time: np.ndarray | None = None,
                    progress: Progress = no_progress,
                    wale: WaleLevels | None = None) -> TraceResult:
    """Trace the knit graph of the stripe forms ``sigma_c`` (courses) and ``sigma_w`` (wales).
    ``wale``: the precomputed ``wale_levels`` of this ``sigma_w`` (checked), else computed."""
    root = _root_vertex(mesh, time)
    progress("trace", 0.0, f"integrating forms from vertex {root}")
    tex_c = integrate(mesh, sigma_c, period_c, period_c / 4.0, root, "course form")
    if wale is None:
        wale = wale_levels(mesh, sigma_w, period_w, time)
    elif (wale.texture.period != period_w or wale.texture.root != root
          or not np.array_equal(wale.sigma_w, sigma_w)):
        raise TraceError("the precomputed wale levels belong to another wale form, period or "
                         "root vertex")
    tex_w, pw = wale.texture, wale.pieces
    lw = [Polyline(list(pl.parts), pl.closed, pl.start_face, pl.end_face) for pl in wale.lines]
    both = np.nonzero((tex_c.face_k != 0) & (tex_w.face_k != 0))[0]
    warnings = []
    if len(both):
        warnings.append(f"{len(both)} face(s) singular in both forms (e.g. face {both[0]})")
    progress("trace", 0.2, "level curves")
    xc = edge_crossings(mesh, tex_c)
    pc = face_pieces(mesh, tex_c, xc)
    lc = chain_pieces(pc, len(xc.t))
    normals, _ = face_normals(mesh)
    grad = _face_gradients(mesh, lifted_values(tex_c, mesh)[:, :3], normals)
    regular = tex_c.face_k == 0
    x = mesh.vertices[mesh.faces]
    dc, fc_ = _piece_directions(pc, x)
    score_c = np.einsum("ij,ij->i", normals[fc_], np.cross(dc, grad[fc_])) * regular[fc_]
    dw, fw_ = _piece_directions(pw, x)
    score_w = np.einsum("ij,ij->i", dw, grad[fw_]) * regular[fw_]
    for lines, score in ((lc, score_c), (lw, score_w)):
        for pl in lines:
            if sum(-score[p] if r else score[p] for p, r in pl.parts) < 0:
                pl.reverse()
    closed_wales = sum(pl.closed for pl in lw)
    if closed_wales:
        warnings.append(f"{closed_wales} closed wale(s): the wale field winds around itself")
    progress("trace", 0.5, f"{len(lc)} course and {len(lw)} wale polylines; placing nodes")
    nodes = _nodes(mesh, pc, pw, lc, lw, min(period_c, period_w) * MERGE_TOL, grad)
    graph, faces, bary, n_inc, n_dec, w = _assemble(mesh, nodes, lc, lw)
    warnings += w
    row_of = graph.row_of()
    row_ends = [(-1, -1)] * (int(row_of.max()) + 1 if graph.n else 0)
    for i in range(graph.n):
        pl = lc[nodes["cpoly"][i]]
        row_ends[row_of[i]] = (pl.start_face, pl.end_face)
    if time is not None:
        t = np.asarray(time, dtype=float)
        pos_t = np.einsum("ij,ij->i", bary, t[mesh.faces[faces]]) if graph.n else np.zeros(0)
        we = graph.wale_edges()
        down = int(np.sum(pos_t[we[:, 1]] < pos_t[we[:, 0]])) if len(we) else 0
        if down:
            warnings.append(f"{down} of {len(we)} wale edges go down in time")
    arc_c, len_c = node_arcs(mesh, pc, lc, nodes["cpoly"], nodes["cpar"])
    arc_w, len_w = node_arcs(mesh, pw, lw, nodes["wpoly"], nodes["wpar"])
    progress("trace", 1.0, f"{graph.n} nodes")
    return TraceResult(graph, faces, bary, tex_c, tex_w, np.nonzero(tex_c.face_k)[0],
                       np.nonzero(tex_w.face_k)[0], row_ends, len(lc), len(lw), n_inc, n_dec,
                       warnings, arc_c, arc_w, nodes["cpoly"], nodes["wpoly"], len_c, len_w,
                       np.array([pl.closed for pl in lc], dtype=bool),
                       np.array([pl.closed for pl in lw], dtype=bool))


def _root_vertex(mesh: Mesh, time: np.ndarray | None) -> int:
    if not mesh.loops:
        return 0
    if time is None:
        return int(mesh.loops[0].vertices[0])
    t = np.asarray(time, dtype=float)
    loop = min(mesh.loops, key=lambda lp: float(np.mean(t[lp.vertices])))
    return int(loop.vertices[0])


def _face_gradients(mesh: Mesh, A: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """∇ of the linear interpolant of corner values A (F, 3): (1/2A) Σ_m A_m (N × e_m)."""
    x = mesh.vertices[mesh.faces]
    n2 = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    area2 = np.maximum(np.linalg.norm(n2, axis=1), 1e-300)
    g = np.zeros((len(A), 3))
    for m in range(3):
        e = x[:, (m + 2) % 3] - x[:, (m + 1) % 3]
        g += A[:, m:m + 1] * np.cross(normals, e)
    return g / area2[:, None]


def _piece_directions(pieces: list[Piece], x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(end − start in 3-D (p, 3), face (p,)) of every piece, for the orientation votes."""
    if not pieces:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    f = np.array([p.face for p in pieces], dtype=np.int64)
    b0 = np.array([p.bary[0] for p in pieces])
    b1 = np.array([p.bary[-1] for p in pieces])
    return np.einsum("pi,pij->pj", b1 - b0, x[f]), f


def _piece_params(lines: list[Polyline], n_pieces: int) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    poly = np.full(n_pieces, -1, dtype=np.int64)
    pos = np.zeros(n_pieces)
    rev = np.zeros(n_pieces, dtype=bool)
    for li, pl in enumerate(lines):
        for k, (p, r) in enumerate(pl.parts):
            poly[p], pos[p], rev[p] = li, k, r
    return poly, pos, rev


def _segment_hits(a: np.ndarray, b: np.ndarray) -> list[tuple[int, float, int, float]]:
    """Intersections of polylines a (K1, 2) and b (K2, 2): (seg_a, u, seg_b, v)."""
    p, r = a[:-1], a[1:] - a[:-1]
    q, s = b[:-1], b[1:] - b[:-1]
    P, R = p[:, None, :], r[:, None, :]
    Q, S = q[None, :, :], s[None, :, :]
    den = R[..., 0] * S[..., 1] - R[..., 1] * S[..., 0]
    qp = Q - P
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (qp[..., 0] * S[..., 1] - qp[..., 1] * S[..., 0]) / den
        v = (qp[..., 0] * R[..., 1] - qp[..., 1] * R[..., 0]) / den
    eps = 1e-12
    ok = (np.abs(den) > 1e-18) & (u >= -eps) & (u <= 1 + eps) & (v >= -eps) & (v <= 1 + eps)
    ia, ib = np.nonzero(ok)
    return [(int(i), float(np.clip(u[i, j], 0, 1)), int(j), float(np.clip(v[i, j], 0, 1)))
            for i, j in zip(ia, ib, strict=True)]


def _nodes(mesh: Mesh, pc: list[Piece], pw: list[Piece], lc: list[Polyline],
           lw: list[Polyline], tol: float, grad: np.ndarray) -> dict[str, np.ndarray]:
    """Course ∩ wale points. ``up`` says whether the wale, walked in its direction, crosses
    the course level upward (along ∇α of the face) at the node."""
    cpoly, cpos, crev = _piece_params(lc, len(pc))
    wpoly, wpos, wrev = _piece_params(lw, len(pw))
    by_face_w: dict[int, list[int]] = {}
    for j, w in enumerate(pw):
        by_face_w.setdefault(w.face, []).append(j)
    rec: list[tuple[int, np.ndarray, int, float, int, float, np.ndarray]] = []
    pairs = [(i, j) for i, c in enumerate(pc) for j in by_face_w.get(c.face, [])]
    simple = [(i, j) for i, j in pairs if len(pc[i].bary) == 2 and len(pw[j].bary) == 2]
    if simple:
        si = np.array([i for i, _ in simple])
        sj = np.array([j for _, j in simple])
        a0 = np.array([pc[i].bary[0] for i in si])
        a1 = np.array([pc[i].bary[1] for i in si])
        b0 = np.array([pw[j].bary[0] for j in sj])
        b1 = np.array([pw[j].bary[1] for j in sj])
        r, q = (a1 - a0)[:, 1:], (b1 - b0)[:, 1:]
        qp = (b0 - a0)[:, 1:]
        den = r[:, 0] * q[:, 1] - r[:, 1] * q[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (qp[:, 0] * q[:, 1] - qp[:, 1] * q[:, 0]) / den
            v = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / den
        eps = 1e-12
        ok = (np.abs(den) > 1e-18) & (u >= -eps) & (u <= 1 + eps) & (v >= -eps) & (v <= 1 + eps)
        u, v = np.clip(u, 0, 1), np.clip(v, 0, 1)
        for n in np.nonzero(ok)[0]:
            i, j = int(si[n]), int(sj[n])
            tc = cpos[i] + (1.0 - u[n] if crev[i] else u[n])
            tw = wpos[j] + (1.0 - v[n] if wrev[j] else v[n])
            wd = (b1[n] - b0[n]) * (-1.0 if wrev[j] else 1.0)
            rec.append((pc[i].face, a0[n] + u[n] * (a1[n] - a0[n]), int(cpoly[i]), float(tc),
                        int(wpoly[j]), float(tw), wd))
    for i, j in pairs:
        c, w = pc[i], pw[j]
        if len(c.bary) == 2 and len(w.bary) == 2:
            continue  # done above, vectorised
        for sa, u, sb, v in _segment_hits(c.bary[:, 1:], w.bary[:, 1:]):
            b = c.bary[sa] + u * (c.bary[sa + 1] - c.bary[sa])
            fc = (sa + u) / (len(c.bary) - 1)
            fw = (sb + v) / (len(w.bary) - 1)
            tc = cpos[i] + (1.0 - fc if crev[i] else fc)
            tw = wpos[j] + (1.0 - fw if wrev[j] else fw)
            wd = (w.bary[sb + 1] - w.bary[sb]) * (-1.0 if wrev[j] else 1.0)
            rec.append((c.face, b, int(cpoly[i]), tc, int(wpoly[j]), tw, wd))
    x = mesh.vertices[mesh.faces]
    kept: list[int] = []
    seen: dict[tuple[int, int], list[int]] = {}
    if rec:
        fr = np.array([r[0] for r in rec])
        br = np.array([r[1] for r in rec])
        pos3 = list(np.einsum("pi,pij->pj", br, x[fr]))
    else:
        pos3 = []
    for k, r in enumerate(rec):
        key = (r[2], r[4])
        if any(np.linalg.norm(pos3[k] - pos3[o]) < tol for o in seen.get(key, [])):
            continue
        seen.setdefault(key, []).append(k)
        kept.append(k)
    return {
        "face": np.array([rec[k][0] for k in kept], dtype=np.int64),
        "bary": np.array([rec[k][1] for k in kept]).reshape(-1, 3),
        "pos": np.array([pos3[k] for k in kept]).reshape(-1, 3),
        "cpoly": np.array([rec[k][2] for k in kept], dtype=np.int64),
        "cpar": np.array([rec[k][3] for k in kept]),
        "wpoly": np.array([rec[k][4] for k in kept], dtype=np.int64),
        "wpar": np.array([rec[k][5] for k in kept]),
        "up": np.array([float(rec[k][6] @ x[rec[k][0]] @ grad[rec[k][0]]) > 0 for k in kept],
                       dtype=bool),
    }


def _assemble(mesh: Mesh, nodes: dict[str, np.ndarray], lc: list[Polyline],
              lw: list[Polyline]):
    n = len(nodes["face"])
    g = KnitGraph(nodes["pos"], np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    warnings: list[str] = []
    for li, pl in enumerate(lc):
        ids = _sorted_on(nodes["cpoly"], nodes["cpar"], li)
        seq = list(zip(ids[:-1], ids[1:], strict=True))
        if pl.closed and len(ids) > 1:
            seq.append((ids[-1], ids[0]))
        for a, b in seq:
            g.row_out[a], g.row_in[b] = b, a
    # (first node, last node, face where the wale is born (or −1), face where it dies)
    wale_ends: list[tuple[int, int, int, int]] = []
    touches = 0
    for li, pl in enumerate(lw):
        ids = _sorted_on(nodes["wpoly"], nodes["wpar"], li)
        if pl.closed:  # linked round as it is: the row graph turns cyclic and the check says so
            for a, b in zip(ids, ids[1:] + ids[:1], strict=True):
                if len(ids) > 1:
                    _link(g, a, b)
            continue
        # split where two consecutive nodes lie on one course polyline and the wale crosses it
        # downward at one of them: the wale only touches that row and turns back, so it gives
        # no wale edge there; each side then ends like a wale at a singular centre (TOUCH) and
        # gets the increase/decrease fix-up below. (Two upward crossings of one row are a
        # helix and stay linked, so the check reports them.)
        segs = [[ids[0]]] if ids else []
        for a, b in zip(ids[:-1], ids[1:], strict=True):
            if nodes["cpoly"][a] == nodes["cpoly"][b] and not (nodes["up"][a]
                                                               and nodes["up"][b]):
                touches += 1
                segs.append([b])
            else:
                _link(g, a, b)
                segs[-1].append(b)
        for k, seg in enumerate(segs):
            born = pl.start_face if k == 0 else TOUCH
            dies = pl.end_face if k == len(segs) - 1 else TOUCH
            wale_ends.append((seg[0], seg[-1], born, dies))
    if touches:
        warnings.append(f"{touches} wale(s) touch a row and turn back (split there)")
    n_inc = n_dec = 0
    for first, last, born, dies in wale_ends:
        if dies != -1:  # wale dies at a centre going up: a decrease above ``last``
            n_dec += _join(g, last, up=True, where=_where(dies), warnings=warnings)
        if born != -1:  # wale born at a centre: an increase below ``first``
            n_inc += _join(g, first, up=False, where=_where(born), warnings=warnings)
    _order_slots(g)
    return g, nodes["face"], nodes["bary"], n_inc, n_dec, warnings


def _join(g: KnitGraph, u: int, up: bool, where: str, warnings: list[str]) -> int:
    """Link a wale end u to the nearest wale neighbour (above if ``up``, else below) of its
    row neighbours that has a free slot; 1 if linked. No neighbour at all means u is in the
    first or last row, where a wale just starts or ends."""
    nbr, own = (g.col_out, g.col_in) if up else (g.col_in, g.col_out)
    near = [int(v) for nb in _row_near(g, u) for v in nbr[nb] if v != NONE and v != u]
    cand = [v for v in near if (own[v] != NONE).sum() < 2]
    if cand and (nbr[u] != NONE).sum() < 2:
        v = min(cand, key=lambda c: np.linalg.norm(g.positions[c] - g.positions[u]))
        if up:
            _link(g, u, v)
        else:
            _link(g, v, u)
        return 1
    if near:
        what = "decrease into" if up else "increase from"
        warnings.append(f"wale {'ending' if up else 'born'} {where}: no node to {what}")
    return 0


def _row_near(g: KnitGraph, i: int) -> list[int]:
    """The row neighbours of node i, then the next ones out (when the nearest are taken)."""
    a, b = int(g.row_in[i]), int(g.row_out[i])
    near = [n for n in (a, b) if n != NONE]
    far = [int(g.row_in[a]) if a != NONE else NONE, int(g.row_out[b]) if b != NONE else NONE]
    return near + [n for n in far if n != NONE and n != i and n not in near]


def _where(face: int) -> str:
    return "where it touches a row" if face == TOUCH else f"in face {face}"


def _sorted_on(poly: np.ndarray, par: np.ndarray, li: int) -> list[int]:
    ids = np.nonzero(poly == li)[0]
    return [int(i) for i in ids[np.argsort(par[ids], kind="stable")]]


def _link(g: KnitGraph, a: int, b: int) -> None:
    sa = 0 if g.col_out[a, 0] == NONE else 1
    sb = 0 if g.col_in[b, 0] == NONE else 1
    if g.col_out[a, sa] != NONE or g.col_in[b, sb] != NONE:
        raise TraceError(f"internal: node {a} or {b} has no free wale slot")
    g.col_out[a, sa] = b
    g.col_in[b, sb] = a


def _order_slots(g: KnitGraph) -> None:
    rows = g.rows()
    pos = np.full(g.n, -1, dtype=np.int64)
    for row in rows:
        pos[row] = np.arange(len(row))
    for arr in (g.col_out, g.col_in):
        for i in np.nonzero((arr != NONE).all(axis=1))[0]:
            a, b = int(arr[i, 0]), int(arr[i, 1])
            if not earlier_along_row(g, a, b, pos):
                arr[i] = (b, a)
