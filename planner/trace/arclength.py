"""Arc length of knit-graph nodes along their level-set polylines (edge lengths on the surface).

A node lies on one course and one wale polyline at parameter ``par = k + u``: part k of the
polyline (``Polyline.parts``), a fraction u ∈ [0, 1] of that part's point list, counted in the
polyline's walking direction. A part's 3-D points are its barycentric points mapped into its
face; its length is the sum of their chords, and the fraction u maps onto it by point index
(the same convention the tracer uses to compute ``par``). The arc length of a node is the length
of the earlier parts plus the walked length inside its part. The length along the surface of
an edge between two nodes of one polyline is then the difference of their arc lengths (for the
closing edge of a closed polyline: the rest of the loop). Unlike the 3-D chord it does not cut
corners where the polyline bends over a mesh edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.curves import Piece, PieceArrays
from planner.trace.polylines import FlatParts, Polyline, flat_parts


def node_arcs(mesh: Mesh, pieces: list[Piece] | PieceArrays, lines: list[Polyline],
              poly: np.ndarray, par: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(arc length of every node along its polyline (n,), length of every polyline (L,))."""
    pa = pieces if isinstance(pieces, PieceArrays) else PieceArrays.from_list(pieces)
    return flat_arcs(mesh.vertices[mesh.faces], pa, flat_parts(lines), poly, par)


@dataclass(frozen=True)
class PieceLengths:
    """Arc lengths inside the pieces of one ``PieceArrays`` (``piece_lengths``): they depend
    on the pieces and the mesh only, so pieces traced once (the wale levels) keep them."""

    length: np.ndarray  # (p,) length of every piece
    cum: np.ndarray  # (c, K) cumulative length at every point of every curved piece (padded)
    row: np.ndarray  # (p,) row of a curved piece in ``cum``, −1 for a straight one


def piece_lengths(x: np.ndarray, pa: PieceArrays) -> PieceLengths:
    """``PieceLengths`` of the pieces pa, from the face corners x (F, 3, 3)."""
    counts = pa.counts
    plen = np.zeros(len(pa))
    two = counts == 2
    if two.any():  # straight pieces (regular faces), vectorised
        idx = np.nonzero(two)[0]
        b0, b1 = pa.bary[pa.start[idx]], pa.bary[pa.start[idx] + 1]
        plen[idx] = np.linalg.norm(np.einsum("mi,mij->mj", b1 - b0, x[pa.face[idx]]), axis=1)
    # curved pieces: cumulative length along their points, one padded row per piece (each
    # piece's points mapped by its own matrix product; norms and sums run along the rows)
    curved = np.flatnonzero(~two)
    row_of = np.full(len(pa), -1, dtype=np.int64)
    row_of[curved] = np.arange(len(curved))
    cum = np.zeros((len(curved), int(counts[curved].max()) if len(curved) else 0))
    if len(curved):
        st = pa.start.tolist()
        pts = np.concatenate([pa.bary[st[i]:st[i + 1]] @ x[f] for i, f in
                              zip(curved.tolist(), pa.face[curved].tolist(), strict=True)])
        nc = counts[curved]
        pad = np.zeros((len(curved), cum.shape[1], 3))
        col = np.arange(len(pts)) - np.repeat(np.cumsum(nc) - nc, nc)
        pad[np.repeat(np.arange(len(curved)), nc), col] = pts
        seg = np.linalg.norm(np.diff(pad, axis=1), axis=2)
        seg[np.arange(cum.shape[1] - 1)[None, :] >= (nc - 1)[:, None]] = 0.0
        cum[:, 1:] = np.cumsum(seg, axis=1)
        plen[curved] = cum[np.arange(len(curved)), nc - 1]
    return PieceLengths(plen, cum, row_of)


def flat_arcs(x: np.ndarray, pa: PieceArrays, flat: FlatParts, poly: np.ndarray,
              par: np.ndarray, lengths: PieceLengths | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
    """``node_arcs`` from the face corners x (F, 3, 3), the pieces and the polylines' parts;
    ``lengths``: ``piece_lengths(x, pa)`` when the caller has them already."""
    if lengths is None:
        lengths = piece_lengths(x, pa)
    counts = pa.counts
    plen, cum, row_of = lengths.length, lengths.cum, lengths.row
    two = counts == 2
    # flat list of (polyline, part): piece, reversed, arc length where the part begins
    piece, rev, n_parts = flat.piece, flat.rev, flat.counts
    offset = np.concatenate([[0], np.cumsum(n_parts)])
    lens = plen[piece] if len(piece) else np.zeros(0)
    csum = np.concatenate([[0.0], np.cumsum(lens)])
    begin = csum[:-1] - np.repeat(csum[offset[:-1]], n_parts)
    totals = csum[offset[1:]] - csum[offset[:-1]]
    if len(poly) == 0:
        return np.zeros(0), totals
    poly = np.asarray(poly, dtype=np.int64)
    k = np.minimum(np.floor(par).astype(np.int64), n_parts[poly] - 1)
    u = np.asarray(par, float) - k
    flat = offset[poly] + k
    pc, rv = piece[flat], rev[flat]
    own = np.where(rv, 1.0 - u, u)  # fraction in the piece's own point order
    s = own * plen[pc]
    for n in np.nonzero(~two[pc])[0].tolist():  # curved pieces: by point index
        c = cum[row_of[pc[n]], :counts[pc[n]]]
        s[n] = float(np.interp(own[n] * (len(c) - 1), np.arange(len(c)), c))
    return begin[flat] + np.where(rv, plen[pc] - s, s), totals


def along(arc: np.ndarray, poly: np.ndarray, totals: np.ndarray, closed: np.ndarray,
          edges: np.ndarray) -> np.ndarray:
    """Length along the polyline of each edge (a, b) whose ends share one (NaN where they do
    not); b is after a in walking order, so a closed polyline's closing edge wraps round."""
    if len(edges) == 0:
        return np.zeros(0)
    a, b = edges[:, 0], edges[:, 1]
    same = poly[a] == poly[b]
    d = arc[b] - arc[a]
    wrap = same & (d < 0) & closed[poly[a]]
    d = np.where(wrap, d + totals[poly[a]], d)
    return np.where(same, np.abs(d), np.nan)
