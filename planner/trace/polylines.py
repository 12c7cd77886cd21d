"""Chaining face pieces into level-set polylines through their shared edge crossings.

A crossing is shared by the pieces of its (one or two) faces, so chains need no distance-based
merging. An open chain ends at a singular-face centre or at a boundary crossing; a closed chain
is a loop. A polyline's ``parts`` list ``(piece id, reversed)`` in walking order.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np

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
    n_p = len(face)
    # attachments (piece, side) of every crossing, in the order (piece, side)
    flat = ends.ravel()
    att = np.flatnonzero(flat != CENTRE)
    xs = flat[att]
    order = np.argsort(xs, kind="stable")
    att, xs = att[order], xs[order]
    n_att = np.bincount(xs, minlength=n_crossings) if len(xs) else np.zeros(n_crossings,
                                                                             dtype=np.int64)
    if n_crossings and n_att.max() > 2:
        x = int(np.flatnonzero(n_att > 2)[0])
        raise TraceError(f"internal: crossing {x} is the end of {int(n_att[x])} curve pieces")
    # across[2p + side]: the (piece, side) on the other side of end ``side`` of piece p, −1
    # for none (a centre, a boundary crossing, or only p itself there)
    across = np.full(2 * n_p, -1, dtype=np.int64)
    pair = np.flatnonzero(xs[1:] == xs[:-1]) if len(xs) else np.zeros(0, dtype=np.int64)
    a, b = att[pair], att[pair + 1]
    other = (a // 2) != (b // 2)
    across[a[other]], across[b[other]] = b[other], a[other]
    is_open = np.zeros(2 * n_p, dtype=bool)
    is_open[flat == CENTRE] = True
    is_open[att[n_att[xs] == 1]] = True
    nxt = across.tolist()
    ends_l = flat.tolist()
    face_l = face.tolist()
    used = [False] * n_p
    out: list[Polyline] = []
    seq: list[int] = []  # 2 p + side_in of every part, in walking order

    def walk(p: int, side_in: int) -> tuple[list[tuple[int, bool]], bool, int]:
        """Walk from piece p entered at end ``side_in``; returns (parts, closed, end face)."""
        parts: list[tuple[int, bool]] = []
        first = p
        while True:
            used[p] = True
            parts.append((p, side_in == 1))
            seq.append(2 * p + side_in)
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
    code = np.array(seq, dtype=np.int64)
    counts = np.fromiter(map(len, (pl.parts for pl in out)), dtype=np.int64, count=len(out))
    return out, _flat(code >> 1, (code & 1).astype(bool), counts)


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
