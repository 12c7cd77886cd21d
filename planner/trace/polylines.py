"""Chaining face pieces into level-set polylines through their shared edge crossings.

A crossing is shared by the pieces of its (one or two) faces, so chains need no distance-based
merging. An open chain ends at a singular-face centre or at a boundary crossing; a closed chain
is a loop. A polyline's ``parts`` list ``(piece id, reversed)`` in walking order.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    attach: list[list[tuple[int, int]]] = [[] for _ in range(n_crossings)]
    for p, pc in enumerate(pieces):
        for side, x in enumerate(pc.ends):
            if x != CENTRE:
                attach[x].append((p, side))
    for x, a in enumerate(attach):
        if len(a) > 2:
            raise TraceError(f"internal: crossing {x} is the end of {len(a)} curve pieces")
    used = [False] * len(pieces)
    out: list[Polyline] = []

    def walk(p: int, side_in: int) -> tuple[list[tuple[int, bool]], bool, int]:
        """Walk from piece p entered at end ``side_in``; returns (parts, closed, end face)."""
        parts: list[tuple[int, bool]] = []
        first = p
        while True:
            used[p] = True
            parts.append((p, side_in == 1))
            x = pieces[p].ends[1 - side_in]
            if x == CENTRE:
                return parts, False, pieces[p].face
            nxt = [(q, s) for q, s in attach[x] if q != p]
            if not nxt:
                return parts, False, -1
            p, side_in = nxt[0]
            if p == first:
                return parts, True, -1

    def is_open_end(p: int, side: int) -> bool:
        x = pieces[p].ends[side]
        return x == CENTRE or len(attach[x]) == 1

    for p in range(len(pieces)):
        if used[p]:
            continue
        for side in (0, 1):
            if is_open_end(p, side):
                start = pieces[p].face if pieces[p].ends[side] == CENTRE else -1
                parts, _, end = walk(p, side)
                out.append(Polyline(parts, False, start, end))
                break
    for p in range(len(pieces)):
        if not used[p]:
            parts, closed, _ = walk(p, 0)
            if not closed:
                raise TraceError("internal: a chain without open ends did not close")
            out.append(Polyline(parts, True, -1, -1))
    return out
