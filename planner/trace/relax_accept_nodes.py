"""Node stage of the acceptance in ``planner.trace.relax`` (module docstring there): every
node takes, among its candidates that keep its row order (gaps ≥ the floors of
``RowLimits``) and an open row's ends, the one maximising Q (``relax_score``) over its own
edges, when that beats its current one.

Nodes of one colour of a greedy colouring share no edge and no row neighbour, so a colour
moves at once with exact gains; passes until none moves. Arcs in P_w, points in model units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.trace.relax_candidates import Acceptance, Candidates
from planner.trace.relax_layout import RowLayout, RowLimits
from planner.trace.relax_params import MAX_PASSES
from planner.trace.relax_score import ScoredEdges, arc_rel, better, score
from planner.trace.tolerances import ARC_SLACK


@dataclass(frozen=True)
class _RowNeighbours:
    """Per node (n,): its row neighbours and the limits they set on its arc (P_w)."""

    prev: np.ndarray  # node before it along the row (−1: none)
    nxt: np.ndarray  # node after it (−1: none)
    gap_before: np.ndarray  # least gap to ``prev``
    gap_after: np.ndarray  # least gap to ``nxt``
    wrap_before: np.ndarray  # L when ``prev`` is across a closed row's seam, else 0
    wrap_after: np.ndarray  # L when ``nxt`` is across the seam, else 0
    lo: np.ndarray  # least arc (an open row's first node), else −inf
    hi: np.ndarray  # largest arc (an open row's last node), else +inf


@dataclass(frozen=True)
class _Incidence:
    """Per node and incident-edge slot (n, D), padded where ``valid`` is False."""

    other: np.ndarray  # the edge's other end (0 in padding)
    valid: np.ndarray  # bool: a real edge in this slot
    target: np.ndarray  # target length, model units (1 in padding)
    on_row: np.ndarray  # bool: a course edge along the row, scored by arcs
    wrap: np.ndarray  # P_w added to its arc difference
    tail: np.ndarray  # bool: the node is the edge's first end
    chord: np.ndarray  # bool: a real edge scored by its chord


def accept_nodes(layout: RowLayout, limits: RowLimits, edges: ScoredEdges,
                 cands: Candidates, choice: np.ndarray) -> Acceptance:
    """Node stage from ``choice`` (n,) (left as it is); ``moved`` counts the nodes whose
    candidate differs from it at the end."""
    x, pos = cands.arcs, cands.points
    n = len(choice)
    start = choice
    choice = choice.copy()
    nb = _row_neighbours(layout, limits, n)
    inc = _incidence(edges, n)
    colour = _colouring(n, inc.other, inc.valid)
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
            ok = (xs >= nb.lo[q, None] - ARC_SLACK) & (xs <= nb.hi[q, None] + ARC_SLACK)
            has_p, has_n = nb.prev[q] >= 0, nb.nxt[q] >= 0
            ok &= ~has_p[:, None] | (xs - (xcur[nb.prev[q]] - nb.wrap_before[q])[:, None]
                                    >= nb.gap_before[q, None] - ARC_SLACK)
            ok &= ~has_n[:, None] | ((xcur[nb.nxt[q]] + nb.wrap_after[q])[:, None] - xs
                                    >= nb.gap_after[q, None] - ARC_SLACK)
            # relative errors (m, C, D), each edge by its own measure (``relax_score``):
            # course edges along the row from the arcs, the others by chords (padding 0:
            # masked)
            rel = np.zeros((len(q), xs.shape[1], inc.other.shape[1]))
            mi, di = np.nonzero(inc.chord[q])
            d = pos_n[q[mi]] - pcur[inc.other[q[mi], di]][:, None, :]
            rel[mi, :, di] = (np.sqrt(np.einsum("mck,mck->mc", d, d))
                              / inc.target[q[mi], di][:, None] - 1.0)
            mi, di = np.nonzero(inc.on_row[q])
            xq, xo = xs[mi], xcur[inc.other[q[mi], di]][:, None]
            t = inc.tail[q[mi], di][:, None]
            rel[mi, :, di] = arc_rel(np.where(t, xq, xo), np.where(t, xo, xq),
                                     inc.wrap[q[mi], di][:, None])
            cnt, dev = score(rel, inc.valid[q][:, None, :])
            best, gain = better(np.where(ok, cnt, -1), dev, choice[q])
            if gain.any():
                mv, to = q[gain], best[gain]
                choice[mv] = to
                pcur[mv], xcur[mv] = pos[to, mv], x[to, mv]
                active[inc.other[mv][inc.valid[mv]]] = True
    return Acceptance(choice, int(np.sum(choice != start)), passes)


def _row_neighbours(layout: RowLayout, limits: RowLimits, n: int) -> _RowNeighbours:
    """Every node's row neighbours, gap floors, seam wraps and open-row end bounds."""
    prev, nxt = np.full(n, -1), np.full(n, -1)
    gap_before, gap_after = np.zeros(n), np.zeros(n)
    wrap_before, wrap_after = np.zeros(n), np.zeros(n)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for k, r in enumerate(layout.rows):
        if len(r) < 2:
            continue
        f = limits.floors[k]
        prev[r[1:]], nxt[r[:-1]] = r[:-1], r[1:]
        gap_before[r[1:]], gap_after[r[:-1]] = f[:len(r) - 1], f[:len(r) - 1]
        lid = layout.line[r[0]]
        if layout.closed[lid]:  # the closing gap wraps round the loop
            prev[r[0]], nxt[r[-1]] = r[-1], r[0]
            gap_before[r[0]] = gap_after[r[-1]] = f[-1]
            wrap_before[r[0]] = wrap_after[r[-1]] = layout.length[lid]
        else:
            lo[r[0]], hi[r[-1]] = limits.lower[k], limits.upper[k]
    return _RowNeighbours(prev, nxt, gap_before, gap_after, wrap_before, wrap_after, lo, hi)


def _incidence(edges: ScoredEdges, n: int) -> _Incidence:
    """Every node's scored edges, one slot each, in edge order."""
    E = edges.ends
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
    tgt = np.where(valid, edges.target[np.maximum(inc, 0)], 1.0)
    e_inc = np.maximum(inc, 0)
    on_row = valid & edges.on_row[e_inc]
    wrap = edges.wrap[e_inc]
    tail = E[e_inc, 0] == np.arange(n)[:, None]
    return _Incidence(other, valid, tgt, on_row, wrap, tail, valid & ~on_row)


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
