"""Row stage of the acceptance in ``planner.trace.relax`` (module docstring there): each row
in turn takes, for all its nodes together, the candidate that maximises Q (``relax_score``)
over the edges touching the row, when that beats its current one; passes until none moves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.trace.relax_candidates import Acceptance, Candidates
from planner.trace.relax_layout import RowLayout
from planner.trace.relax_params import MAX_PASSES
from planner.trace.relax_score import ScoredEdges, arc_rel, better, score


@dataclass(frozen=True)
class _RowEdges:
    """One row's scored edges, split by measure: chords (``chord_*``) and arcs (``arc_*``).
    Ends are node ids; ``own_*`` marks the ends on this row (read at every candidate, the
    others at their current one); ``chord_p*`` (C, m, 3) and ``arc_x*`` (C, m) hold the own
    ends' values at every candidate (the others' entries unused)."""

    chord_a: np.ndarray
    chord_b: np.ndarray
    own_ca: np.ndarray
    own_cb: np.ndarray
    chord_pa: np.ndarray
    chord_pb: np.ndarray
    arc_a: np.ndarray
    arc_b: np.ndarray
    own_xa: np.ndarray
    own_xb: np.ndarray
    arc_xa: np.ndarray
    arc_xb: np.ndarray
    target: np.ndarray  # (chord edges,) model units
    wrap: np.ndarray  # (arc edges,) P_w
    back: np.ndarray  # permutation from (chords, arcs) back to the row's edge order
    near: list[int]  # rows sharing an edge with this one (itself included)


def accept_rows(layout: RowLayout, edges: ScoredEdges, cands: Candidates) -> Acceptance:
    """Row stage from the traced state (every node on candidate 0). A row is scored again
    only when a row it shares an edge with has moved since (otherwise its score, and so its
    verdict, is the one it had)."""
    rows, E = layout.rows, edges.ends
    pos, x = cands.points, cands.arcs
    n = x.shape[1]
    choice = np.zeros(n, dtype=np.int64)
    row_of = np.empty(n, dtype=np.int64)
    for k, r in enumerate(rows):
        row_of[r] = k
    local = [_row_edges(k, e, row_of, edges, cands)
             for k, e in _edges_by_row(row_of, E, len(rows))]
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
            le = local[k]
            # the other rows' ends at their current candidates; this row's at every one
            pa = np.where(le.own_ca[None, :, None], le.chord_pa,
                          pos[choice[le.chord_a], le.chord_a][None])
            pb = np.where(le.own_cb[None, :, None], le.chord_pb,
                          pos[choice[le.chord_b], le.chord_b][None])
            xc = np.where(le.own_xa[None, :], le.arc_xa, x[choice[le.arc_a], le.arc_a][None])
            xd = np.where(le.own_xb[None, :], le.arc_xb, x[choice[le.arc_b], le.arc_b][None])
            rel = np.concatenate([np.linalg.norm(pa - pb, axis=2) / le.target - 1.0,
                                  arc_rel(xc, xd, le.wrap)], axis=1)[:, le.back]
            best, gain = better(*score(rel), np.array(cur[k]))
            if gain:
                cur[k] = int(best)
                choice[rows[k]] = cur[k]
                moved = True
                for j in le.near:
                    if j != k:
                        active[j] = True
        if not moved:
            break
    return Acceptance(choice, int(np.sum(cur > 0)), passes)


def _edges_by_row(row_of: np.ndarray, E: np.ndarray, R: int):
    """Yield (row, its edge ids) for rows 0 … R − 1: every edge with an end on the row."""
    ra, rb = row_of[E[:, 0]], row_of[E[:, 1]]
    cross = np.nonzero(ra != rb)[0]
    pairs = np.concatenate([np.column_stack([ra, np.arange(len(E))]),
                            np.column_stack([rb[cross], cross])])
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    cut = np.searchsorted(pairs[:, 0], np.arange(R + 1)).tolist()
    for k in range(R):
        yield k, pairs[cut[k]:cut[k + 1], 1]


def _row_edges(k: int, e: np.ndarray, row_of: np.ndarray, edges: ScoredEdges,
               cands: Candidates) -> _RowEdges:
    """Row k's edges ``e`` split by measure (chords, arcs along the row), with the own ends'
    values at every candidate and the rows across its edges."""
    E, pos, x = edges.ends, cands.points, cands.arcs
    every = np.arange(pos.shape[0])[:, None]
    arc = edges.on_row[e]
    parts = []
    for by_arc in (False, True):
        es = e[arc == by_arc]
        a, b = E[es, 0], E[es, 1]
        own_a, own_b = row_of[a] == k, row_of[b] == k
        ia, ib = np.where(own_a, every, 0), np.where(own_b, every, 0)
        vals = (x[ia, a], x[ib, b]) if by_arc else (pos[ia, a], pos[ib, b])
        parts.append((a, b, own_a, own_b, *vals))
    back = np.argsort(np.concatenate([np.flatnonzero(~arc), np.flatnonzero(arc)]))
    near = np.unique(np.concatenate([row_of[E[e, 0]], row_of[E[e, 1]]])).tolist()
    return _RowEdges(*parts[0], *parts[1], edges.target[e[~arc]], edges.wrap[e[arc]], back,
                     near)
