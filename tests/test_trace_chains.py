"""``polylines.chain_flat`` (chains found by pointer doubling, not walked) against a plain walk
of the documented rule on random piece sets: open chains from every piece with an open end in
piece order (entered at that end), then closed chains from every piece left (entered at end
0); pieces shuffled, reversed at random, ending at centres or boundary crossings."""

from __future__ import annotations

import numpy as np
import pytest

from planner.trace.curves import CENTRE
from planner.trace.polylines import chain_flat
from planner.trace.texture import TraceError


def _random_pieces(rng: np.random.Generator, chains: int) -> tuple[np.ndarray, np.ndarray, int]:
    """(face (p,), ends (p, 2), crossings) of random open and closed chains."""
    ends: list[list[int]] = []
    n_x = 0
    for _ in range(chains):
        closed = rng.random() < 0.4
        m = int(rng.integers(2 if closed else 1, 12))
        links = list(range(n_x, n_x + m - 1 + closed))  # crossings between pieces
        n_x += len(links)
        outer = []
        for _ in range(0 if closed else 2):  # a centre or a boundary crossing of its own
            if rng.random() < 0.5:
                outer.append(CENTRE)
            else:
                outer.append(n_x)
                n_x += 1
        for k in range(m):
            a = links[k - 1] if k > 0 else (links[-1] if closed else outer[0])
            b = links[k] if k < m - 1 or closed else outer[1]
            ends.append([a, b] if rng.random() < 0.5 else [b, a])
    perm = rng.permutation(len(ends))
    xperm = rng.permutation(n_x)
    e = np.array(ends, dtype=np.int64)[perm]
    e = np.where(e == CENTRE, CENTRE, xperm[np.maximum(e, 0)])
    return rng.integers(0, 50, len(e)), e, n_x


def _walked(face: np.ndarray, ends: np.ndarray) -> list[tuple[list[tuple[int, bool]], bool,
                                                               int, int]]:
    """The chains by the plain rule: (parts, closed, start face, end face)."""
    at: dict[int, list[tuple[int, int]]] = {}
    for p, pair in enumerate(ends.tolist()):
        for side, x in enumerate(pair):
            if x != CENTRE:
                at.setdefault(x, []).append((p, side))
    used = [False] * len(face)
    out = []

    def walk(p: int, side: int):
        parts = []
        first = p
        while True:
            used[p] = True
            parts.append((p, side == 1))
            x = int(ends[p, 1 - side])
            if x == CENTRE:
                return parts, int(face[p])
            nxt = [a for a in at[x] if a[0] != p]
            if not nxt:
                return parts, -1
            p, side = nxt[0]
            if p == first:
                return parts, None

    def open_end(p: int, side: int) -> bool:
        x = int(ends[p, side])
        return x == CENTRE or len(at[x]) == 1

    for p in range(len(face)):
        if not used[p] and (open_end(p, 0) or open_end(p, 1)):
            side = 0 if open_end(p, 0) else 1
            start = int(face[p]) if ends[p, side] == CENTRE else -1
            parts, end = walk(p, side)
            out.append((parts, False, start, end))
    for p in range(len(face)):
        if not used[p]:
            parts, end = walk(p, 0)
            assert end is None
            out.append((parts, True, -1, -1))
    return out


@pytest.mark.parametrize("seed", range(25))
def test_chains_are_the_walked_chains(seed):
    face, ends, n_x = _random_pieces(np.random.default_rng(seed), 1 + seed)
    lines, flat = chain_flat(face, ends, n_x)
    want = _walked(face, ends)
    assert [(pl.parts, pl.closed, pl.start_face, pl.end_face) for pl in lines] == want
    assert flat.counts.tolist() == [len(w[0]) for w in want]
    assert list(zip(flat.piece.tolist(), flat.rev.tolist(), strict=True)) == \
        [part for w in want for part in w[0]]
    assert flat.line.tolist() == [li for li, w in enumerate(want) for _ in w[0]]


def test_no_pieces_no_chains():
    lines, flat = chain_flat(np.zeros(0, dtype=np.int64), np.zeros((0, 2), dtype=np.int64), 0)
    assert lines == [] and len(flat.piece) == 0 and len(flat.counts) == 0


def test_a_piece_with_both_ends_at_one_crossing_is_refused():
    # the crossing links nothing (its two ends are one piece's) and is not open either
    face, ends = np.array([3, 4]), np.array([[0, 0], [CENTRE, 1]])
    with pytest.raises(TraceError, match="did not close"):
        chain_flat(face, ends, 2)
