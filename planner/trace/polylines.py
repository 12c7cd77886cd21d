"""Chaining face pieces into level-set polylines through their shared edge crossings.

A crossing is shared by the pieces of its (one or two) faces, so chains need no distance-based
merging. An open chain ends at a singular-face centre or at a boundary crossing; a closed chain
is a loop. A polyline's ``parts`` list ``(piece id, reversed)`` in walking order.

The walking order is a rule (open chains from every piece with an open end, in piece order,
entered there; then closed chains from every piece left, entered at end 0), but the chains are
found without walking (``chain_arrays``: components of the crossing links, places along each
chain by pointer doubling) and kept as arrays (``Chains``); ``Polyline`` records are made only
for callers that want them.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from planner.forest import climb
from planner.trace.curves import CENTRE, Piece
from planner.trace.texture import TraceError


@dataclass
class Polyline:
    parts: list[tuple[int, bool]]
    closed: bool
    start_face: int  # singular face where the walk starts at its centre, else −1
    end_face: int  # singular face where the walk ends at its centre, else −1

    def reverse(self) -> None:
        self.parts = [(p, not r) for p, r in reversed(self.parts)]
        self.start_face, self.end_face = self.end_face, self.start_face


def chain_pieces(pieces: list[Piece], n_crossings: int) -> list[Polyline]:
    face = np.fromiter((p.face for p in pieces), dtype=np.int64, count=len(pieces))
    ends = np.array([p.ends for p in pieces], dtype=np.int64).reshape(-1, 2)
    return chain_ends(face, ends, n_crossings)


def chain_ends(face: np.ndarray, ends: np.ndarray, n_crossings: int) -> list[Polyline]:
    """``chain_pieces`` from the pieces' faces (p,) and end crossing ids (p, 2) alone."""
    return chain_flat(face, ends, n_crossings)[0]


def chain_flat(face: np.ndarray, ends: np.ndarray, n_crossings: int
               ) -> tuple[list[Polyline], FlatParts]:
    """``chain_ends`` and the ``flat_parts`` of its polylines, collected on the walk."""
    chains = chain_arrays(face, ends, n_crossings)
    return chains.polylines(), chains.flat


@dataclass
class Chains:
    """Polylines as arrays (``chain_arrays``): their parts, line after line, and per line
    whether it is closed and the singular faces at its ends (−1 for none)."""

    flat: FlatParts
    closed: np.ndarray  # (L,) bool
    start_face: np.ndarray  # (L,) int: as ``Polyline.start_face``
    end_face: np.ndarray  # (L,) int

    def __len__(self) -> int:
        return len(self.closed)

    def polylines(self) -> list[Polyline]:
        """The same lines as ``Polyline`` records."""
        parts = list(zip(self.flat.piece.tolist(), self.flat.rev.tolist(), strict=True))
        ends = np.cumsum(self.flat.counts).tolist()
        return [Polyline(parts[e - m:e], c, s, t) for e, m, c, s, t in
                zip(ends, self.flat.counts.tolist(), self.closed.tolist(),
                    self.start_face.tolist(), self.end_face.tolist(), strict=True)]

    def reversed(self, flip: np.ndarray) -> Chains:
        """The lines after ``Polyline.reverse()`` of every line with ``flip`` (L,) set."""
        return Chains(self.flat.reversed(flip), self.closed,
                      np.where(flip, self.end_face, self.start_face),
                      np.where(flip, self.start_face, self.end_face))


def chains_of(lines: list[Polyline]) -> Chains:
    """``Chains`` of a list of polylines."""
    return Chains(flat_parts(lines), np.array([pl.closed for pl in lines], dtype=bool),
                  np.array([pl.start_face for pl in lines], dtype=np.int64),
                  np.array([pl.end_face for pl in lines], dtype=np.int64))


def chain_arrays(face: np.ndarray, ends: np.ndarray, n_crossings: int) -> Chains:
    """``chain_flat`` as ``Chains`` (no ``Polyline`` records made)."""
    n_p = len(face)
    # attachments (piece, side) of every crossing (at most two: the smaller and larger id)
    flat = ends.ravel()
    att = np.flatnonzero(flat != CENTRE)
    xs = flat[att]
    n_att = np.bincount(xs, minlength=n_crossings) if len(xs) else np.zeros(n_crossings,
                                                                             dtype=np.int64)
    if n_crossings and n_att.max() > 2:
        x = int(np.flatnonzero(n_att > 2)[0])
        raise TraceError(f"internal: crossing {x} is the end of {int(n_att[x])} curve pieces")
    # across[2p + side]: the (piece, side) on the other side of end ``side`` of piece p, −1
    # for none (a centre, a boundary crossing, or only p itself there)
    across = np.full(2 * n_p, -1, dtype=np.int64)
    lo = np.full(n_crossings, len(flat), dtype=np.int64)
    hi = np.full(n_crossings, -1, dtype=np.int64)
    np.minimum.at(lo, xs, att)
    np.maximum.at(hi, xs, att)
    two = n_att == 2
    a, b = lo[two], hi[two]
    other = (a // 2) != (b // 2)
    across[a[other]], across[b[other]] = b[other], a[other]
    is_open = np.zeros(2 * n_p, dtype=bool)
    is_open[flat == CENTRE] = True
    is_open[att[n_att[xs] == 1]] = True
    if ((across < 0) & ~is_open).any():  # a crossing twice the end of one piece: walk as the
        return chains_of(_walk_chains(face, flat, across, is_open))  # rule says
    return _chains_by_doubling(face, flat, across, is_open)


def _chains_by_doubling(face: np.ndarray, flat: np.ndarray, across: np.ndarray,
                        is_open: np.ndarray) -> Chains:
    """The chains of ``_walk_chains`` without walking: pieces are grouped into chains (the
    components of the crossing links), each chain gets the start the walk would take (open:
    the smallest piece with an open end, entered there; closed: its smallest piece, entered
    at end 0) and every state ``2 p + side_in`` its distance from that start by pointer
    doubling; chains come open first, then closed, each by its start piece. Needs every end
    linked or open."""
    n_p = len(face)
    if not n_p:
        none = np.zeros(0, dtype=np.int64)
        return Chains(_flat(none, none.astype(bool), none), none.astype(bool), none, none)
    linked = np.flatnonzero(across >= 0)  # in piece order: the rows of the link matrix
    indptr = np.zeros(n_p + 1, dtype=np.int64)
    np.cumsum(np.bincount(linked >> 1, minlength=n_p), out=indptr[1:])
    links = sp.csr_matrix((np.ones(len(linked)), across[linked] >> 1, indptr),
                          shape=(n_p, n_p))
    n_c, comp = connected_components(links, directed=False)
    pieces = np.arange(n_p, dtype=np.int64)
    open_piece = is_open.reshape(-1, 2).any(axis=1)
    closed = np.ones(n_c, dtype=bool)
    closed[comp[open_piece]] = False
    first = np.full(n_c, n_p, dtype=np.int64)  # open: smallest piece with an open end
    np.minimum.at(first, comp[open_piece], pieces[open_piece])
    smallest = np.full(n_c, n_p, dtype=np.int64)
    np.minimum.at(smallest, comp, pieces)
    first[closed] = smallest[closed]
    start = 2 * first + (~closed & ~is_open[2 * first])  # side 1 only where end 0 is linked
    # the state entered before state s = 2 p + side_in is the one leaving through across[s];
    # a closed chain is cut before its start both ways round, so every state lies on a path
    pred = np.where(across >= 0, across ^ 1, -1)
    pred[2 * first[closed]] = pred[2 * first[closed] + 1] = -1
    ids = np.arange(2 * n_p, dtype=np.int64)
    jump, dist = climb(np.where(pred >= 0, pred, ids), (pred >= 0).astype(np.int64))
    forward = np.flatnonzero(jump == start[comp[ids >> 1]])
    if len(forward) != n_p:
        raise TraceError("internal: the chains do not walk every curve piece once")
    rank = np.empty(n_c, dtype=np.int64)  # chains: open first, then closed, by start piece
    by_rank = np.lexsort((first, closed))
    rank[by_rank] = np.arange(n_c)
    counts = np.bincount(rank[comp], minlength=n_c)
    seq = np.empty(n_p, dtype=np.int64)
    seq[(np.cumsum(counts) - counts)[rank[comp[forward >> 1]]] + dist[forward]] = forward
    last = seq[np.cumsum(counts) - 1]
    starts_at = np.where(~closed & (flat[start] == CENTRE), face[first], -1)[by_rank]
    ends_at = np.where(~closed[by_rank] & (flat[last ^ 1] == CENTRE), face[last >> 1], -1)
    return Chains(_flat(seq >> 1, (seq & 1).astype(bool), counts), closed[by_rank],
                  starts_at, ends_at)


def _walk_chains(face: np.ndarray, flat: np.ndarray, across: np.ndarray, is_open: np.ndarray
                 ) -> list[Polyline]:
    """The chains walked piece by piece: open ones from every piece with an open end (in
    piece order, skipping pieces walked already), then closed ones from every piece left."""
    n_p = len(face)
    nxt = across.tolist()
    ends_l = flat.tolist()
    face_l = face.tolist()
    used = [False] * n_p
    out: list[Polyline] = []

    def walk(p: int, side_in: int) -> tuple[list[tuple[int, bool]], bool, int]:
        """Walk from piece p entered at end ``side_in``; returns (parts, closed, end face)."""
        parts: list[tuple[int, bool]] = []
        first = p
        while True:
            used[p] = True
            parts.append((p, side_in == 1))
            out_end = 2 * p + 1 - side_in
            if ends_l[out_end] == CENTRE:
                return parts, False, face_l[p]
            q = nxt[out_end]
            if q < 0:
                return parts, False, -1
            p, side_in = q >> 1, q & 1
            if p == first:
                return parts, True, -1

    open_l = is_open.tolist()
    for p in np.flatnonzero(is_open.reshape(-1, 2).any(axis=1)).tolist():
        if used[p]:
            continue
        side = 0 if open_l[2 * p] else 1
        start = face_l[p] if ends_l[2 * p + side] == CENTRE else -1
        parts, _, end = walk(p, side)
        out.append(Polyline(parts, False, start, end))
    for p in range(n_p):
        if not used[p]:
            parts, closed, _ = walk(p, 0)
            if not closed:
                raise TraceError("internal: a chain without open ends did not close")
            out.append(Polyline(parts, True, -1, -1))
    return out


@dataclass
class FlatParts:
    """The parts of a list of polylines, line after line, as arrays."""

    line: np.ndarray  # (q,) polyline of every part
    piece: np.ndarray  # (q,) piece id
    rev: np.ndarray  # (q,) bool: walked from its end 1 to its end 0
    k: np.ndarray  # (q,) place within its polyline
    counts: np.ndarray  # (L,) number of parts of every polyline

    def reversed(self, flip: np.ndarray) -> FlatParts:
        """The parts after ``Polyline.reverse()`` of every line with ``flip`` (L,) set."""
        f = flip[self.line]
        k = np.where(f, self.counts[self.line] - 1 - self.k, self.k)
        at = np.repeat(np.cumsum(self.counts) - self.counts, self.counts) + k
        piece = np.empty_like(self.piece)
        rev = np.empty_like(self.rev)
        piece[at], rev[at] = self.piece, self.rev ^ f
        return _flat(piece, rev, self.counts)


def flat_parts(lines: list[Polyline]) -> FlatParts:
    """The parts of all lines, line after line."""
    counts = np.fromiter(map(len, (pl.parts for pl in lines)), dtype=np.int64, count=len(lines))
    q = int(counts.sum())
    both = np.fromiter(chain.from_iterable(chain.from_iterable(pl.parts for pl in lines)),
                       dtype=np.int64, count=2 * q).reshape(q, 2)
    return _flat(both[:, 0], both[:, 1].astype(bool), counts)


def _flat(piece: np.ndarray, rev: np.ndarray, counts: np.ndarray) -> FlatParts:
    line = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    k = np.arange(len(piece), dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    return FlatParts(line, piece, rev, k, counts)
