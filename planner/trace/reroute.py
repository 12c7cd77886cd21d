"""Repair of dead-end stitches after the tracer's wale joins (issue 11, item 3).

A dead end (``planner.knitgraph.deadends``) is a node u with no wale child in a row that goes
on: the tracer found a wale ending at u (a decrease) but every wale successor of u's row
neighbours already had two wale parents (several wales ending side by side, 2-3 in one face
or near a cap's tip). Left so, u's loop is a dropped stitch. Two repairs, tried in order:

1. **Shift the decrease along the row** (``shift_plan``). Walking from u along its row (both
   ways, the shorter plan wins), u takes the near child c of its neighbour s; where c already
   has two parents (s and the next node s' along), s' gives c up and looks for a child in
   turn, one step further. The walk ends at the first child with a free slot, which becomes
   the decrease. Every link stays between the same two rows and no two wale links cross, so
   the row graph (and with it every helix verdict S2 acts on) is unchanged: the wales between
   u and the free slot lean by one stitch, and the decrease moves there. (Where c decreases
   s and the node on u's other side, over u, u takes s's place in c and s walks on.)
2. **Move the decrease down a row** (``lower``), where the row above has no free slot within
   reach (its stitches are all decreases already, e.g. the last rows of a cap): u leaves its
   row (its row neighbours are linked to each other, so its row has the one stitch fewer that
   the row above has) and each wale parent of u that has no other child is joined to its
   row's next row (``tracer._join``, then a shift) or lowered in turn, at most
   ``LOWER_ROWS`` rows down. A parent that was an increase just loses that child.
   (``lower_decrease`` is this repair alone; the tracer calls it with one row as soon as
   a decrease is stuck, before this pass, so what reaches this pass needs more.)

Before them, a dead end with no wale parent either (a stitch cast on in a short row and
never knit through) is simply taken out of its row: it holds nothing. After them, where the
rows above u's row are a tube's last rows, fed by u's row alone and too small to take it (a
cap's tip narrowing faster than two stitches into one), those rows are dropped and u's row
closes the tip (the scheduler's closing bind-off), one row lower.

A dead end no repair can mend stays (the knit check refuses the graph, naming it) and
its warning says so. Every repair is reported in one line (what moved, where).
(An earlier attempt lowered every stuck decrease without trying the shift first; the
lowering cascaded at a hat's tip and, dropping nodes, lengthened course edges.)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.knitgraph.deadends import dead_ends
from planner.knitgraph.graph import NONE, KnitGraph

SHIFT_REACH = 16  # nodes along the row a decrease may move (each step: one node)
LOWER_ROWS = 3  # rows a decrease may move down when no shift reaches a free slot


@dataclass
class RerouteReport:
    """What the repair did: counts of each repair and one line per repaired dead end."""

    shifted: int = 0
    lowered: int = 0
    merged: int = 0  # stitches with neither parent nor child taken out of their row
    tips: int = 0  # tips closed one row lower
    left: list[int] = field(default_factory=list)  # dead ends no repair could mend
    dropped: list[int] = field(default_factory=list)  # nodes taken out of their row
    increases: int = 0  # change in the number of increases (lowering cancels some)
    decreases: int = 0  # change in the number of decreases
    lines: list[str] = field(default_factory=list)


Join = Callable[[KnitGraph, int, bool], int]


def repair_dead_ends(g: KnitGraph, join: Join, where: Callable[[int], str]) -> RerouteReport:
    """Mend every dead end of g in place (module docstring). ``join`` is the tracer's wale
    join (1 linked, −1 every slot taken, 0 nothing above); ``where(u)`` names the place of
    node u for the report (its face)."""
    rep = RerouteReport()
    todo = dead_ends(g).tolist()
    now = set(todo)  # the dead ends of g as it is (recounted only after g changed)
    changed = False
    for u in todo:
        if changed:
            now, changed = set(dead_ends(g).tolist()), False
        if u not in now:  # mended by an earlier repair (a lowering re-joins parents, a
            continue  # closed tip makes its row the top)
        changed = True  # every branch below but the last changes g
        if not _parents(g, u):  # cast on and never knit through: it holds nothing
            _drop_from_row(g, u)
            rep.dropped.append(u)
            rep.merged += 1
            rep.lines.append(f"dead end {where(u)}: a stitch with no wale parent or child, "
                             "taken out of its row (its neighbours join)")
            continue
        steps = _shift(g, u)
        if steps is not None:
            rep.shifted += 1
            rep.decreases += 1
            rep.lines.append(f"dead end {where(u)}: decrease moved {steps} stitch(es) along "
                             "its row (the wales between lean by one stitch)")
            continue
        low = lower_decrease(g, u, join, LOWER_ROWS)
        if low is not None:
            rep.lowered += 1
            rep.dropped += low.dropped
            rep.increases += low.increases
            rep.decreases += low.decreases
            rep.lines.append(low.line(where(u)))
            continue
        top = _tip_rows(g, u)
        if top:
            for v in top:
                rep.decreases -= len(_parents(g, v)) == 2
                for p in _parents(g, v):
                    _unlink(g, p, v)
                g.row_in[v] = g.row_out[v] = NONE
            rep.dropped += top
            rep.tips += 1
            rep.lines.append(f"dead end {where(u)}: the tip's last row ({len(top)} "
                             "stitch(es)) cannot take the row below, which closes the tip "
                             "instead (bound off one row lower)")
        else:
            changed = False  # shift, lowering and tip found nothing: g is as it was
            rep.left.append(u)
            rep.lines.append(f"dead end {where(u)}: no free stitch above within "
                             f"{SHIFT_REACH} stitches or {LOWER_ROWS} rows down (a dropped "
                             "stitch; the knit check refuses the graph)")
    return rep


def _tip_rows(g: KnitGraph, u: int) -> list[int]:
    """The nodes of the rows above u's row when all of them are top rows (no children) fed
    by u's row alone, so that u's row can close the tip instead; else []."""
    row = _row_nodes(g, u)
    mine = set(row)
    above = {c for v in row for c in _children(g, v)}
    top = sorted({w for c in above for w in _row_nodes(g, c)})
    if not top or any(_children(g, w) for w in top):
        return []
    if any(p not in mine for w in top for p in _parents(g, w)):
        return []
    return top


def _row_nodes(g: KnitGraph, v: int) -> list[int]:
    """Every node of v's row (both ways from v; once round a closed row)."""
    out = [v]
    a = int(g.row_out[v])
    while a not in (NONE, v):
        out.append(a)
        a = int(g.row_out[a])
    if a == v:
        return out
    a = int(g.row_in[v])
    while a != NONE:
        out.append(a)
        a = int(g.row_in[a])
    return out


def shift_plan(g: KnitGraph, u: int, direction: int) -> list[tuple[int, int, int]] | None:
    """The links that shift a decrease from the dead end u along its row in ``direction``
    (+1: along row_out, −1: along row_in), as (a, c, +1 link / −1 unlink) in order; None if
    no free slot lies within ``SHIFT_REACH`` nodes or the links there are not a plain
    staircase (a child with a parent that is not the next node along)."""
    step = g.row_out if direction > 0 else g.row_in
    back = int((g.row_in if direction > 0 else g.row_out)[u])
    ops: list[tuple[int, int, int]] = []
    p, s = u, int(step[u])
    for k in range(SHIFT_REACH):
        if s == NONE or s == u:
            return None
        kids = _children(g, s)
        if not kids:
            return None
        c = kids[0] if len(kids) == 1 else _toward(g, kids, p, direction)
        parents = _parents(g, c)
        if c == p or p in parents:  # rows that wind into themselves: no plain staircase
            return None
        if len(parents) == 1:
            return ops + [(p, c, 1)]
        if k == 0 and back not in (NONE, s) and set(parents) == {s, back}:
            # c decreases s and the node behind u, over u: u takes s's place in it
            ops += [(s, c, -1), (u, c, 1)]
            p, s = s, int(step[s])
            continue
        nxt = int(step[s])
        if len(kids) == 2 or nxt == NONE or nxt == u or set(parents) != {s, nxt}:
            return None
        ops += [(nxt, c, -1), (p, c, 1)]
        p, s = nxt, int(step[nxt])
    return None


def _shift(g: KnitGraph, u: int) -> int | None:
    """Apply the shorter of the two shift plans from u (ties: the shorter new links); returns
    the nodes the decrease moved, or None when neither way reaches a free slot."""
    plans = [p for p in (shift_plan(g, u, 1), shift_plan(g, u, -1)) if p is not None]
    if not plans:
        return None

    def cost(plan: list[tuple[int, int, int]]) -> tuple[int, float]:
        new = [(a, c) for a, c, op in plan if op > 0]
        return len(plan), float(sum(np.linalg.norm(g.positions[c] - g.positions[a])
                                    for a, c in new))

    best = min(plans, key=cost)
    for a, c, op in best:
        if op > 0:
            _link(g, a, c)
        else:
            _unlink(g, a, c)
    return (len(best) + 1) // 2


@dataclass(frozen=True)
class Lowered:
    """What moving one decrease down changed (``lower_decrease``)."""

    rows: int  # rows the decrease moved down
    dropped: list[int]  # nodes taken out of their rows
    increases: int  # change in the number of increases (a cancelled increase: −1)
    decreases: int  # change in the number of decreases

    def line(self, where: str, when: str = "") -> str:
        """The report line; ``when`` (e.g. " as the wales were joined") says which pass."""
        return (f"dead end {where}: decrease moved down {self.rows} row(s){when} "
                f"({len(self.dropped)} stitch(es) out of their rows)")


def lower_decrease(g: KnitGraph, u: int, join: Join, rows: int) -> Lowered | None:
    """Move the decrease that the wale end u could not make down (module docstring, repair 2),
    at most ``rows`` rows; g is changed only when that mends it (else None, g unchanged)."""
    snapshot = _copy(g)
    work = _Lowering(g, join, rows)
    if work.lower(u, 0):
        return Lowered(work.depth, work.dropped, work.d_inc, work.d_dec)
    _restore(g, snapshot)
    return None


class _Lowering:
    """One dead end moved down (module docstring, repair 2); records what it changed."""

    def __init__(self, g: KnitGraph, join: Join, rows: int):
        self.g, self.join, self.rows = g, join, rows
        self.dropped: list[int] = []
        self.d_inc = self.d_dec = 0
        self.depth = 0

    def lower(self, u: int, depth: int) -> bool:
        g = self.g
        if depth == self.rows:
            return False
        parents = _parents(g, u)
        if not parents:  # a cast-on node: nothing below to decrease instead
            return False
        self.depth = max(self.depth, depth + 1)
        _drop_from_row(g, u)
        self.dropped.append(u)
        self.d_dec -= len(parents) == 2
        for p in parents:  # all first: u must not be found as a free node below
            _unlink(g, p, u)
        for p in parents:
            if _children(g, p):  # p was an increase: it and u's end cancel
                self.d_inc -= 1
                continue
            done = self.join(g, p, True)
            if done == 1 or _shift(g, p) is not None:
                self.d_dec += 1
            elif not self.lower(p, depth + 1):
                return False
        return True


def _children(g: KnitGraph, v: int) -> list[int]:
    return [int(c) for c in g.col_out[v] if c != NONE]


def _parents(g: KnitGraph, v: int) -> list[int]:
    return [int(c) for c in g.col_in[v] if c != NONE]


def _toward(g: KnitGraph, kids: list[int], p: int, direction: int) -> int:
    """Of an increase's two children, the one on p's side (p lies against ``direction``):
    the earlier along the row when they are neighbours, else the nearer to p."""
    a, b = kids
    if g.row_out[a] == b:
        return a if direction > 0 else b
    if g.row_out[b] == a:
        return b if direction > 0 else a
    da, db = (float(np.linalg.norm(g.positions[k] - g.positions[p])) for k in kids)
    return a if da <= db else b


def _link(g: KnitGraph, a: int, b: int) -> None:
    sa = 0 if g.col_out[a, 0] == NONE else 1
    sb = 0 if g.col_in[b, 0] == NONE else 1
    g.col_out[a, sa] = b
    g.col_in[b, sb] = a


def _unlink(g: KnitGraph, a: int, b: int) -> None:
    """Remove the wale link a → b, keeping a present entry first in each pair."""
    for arr, i, j in ((g.col_out, a, b), (g.col_in, b, a)):
        rest = [int(x) for x in arr[i] if x != NONE and x != j]
        arr[i] = rest + [NONE] * (2 - len(rest))


def _drop_from_row(g: KnitGraph, u: int) -> None:
    """Take node u out of its row, linking its row neighbours to each other."""
    a, b = int(g.row_in[u]), int(g.row_out[u])
    g.row_in[u] = g.row_out[u] = NONE
    if a == b:  # a closed row of two (or u alone): the other node is left alone
        if a != NONE:
            g.row_in[a] = g.row_out[a] = NONE
        return
    if a != NONE:
        g.row_out[a] = b
    if b != NONE:
        g.row_in[b] = a


def _copy(g: KnitGraph) -> tuple[np.ndarray, ...]:
    return g.row_in.copy(), g.row_out.copy(), g.col_in.copy(), g.col_out.copy()


def _restore(g: KnitGraph, snap: tuple[np.ndarray, ...]) -> None:
    g.row_in[:], g.row_out[:], g.col_in[:], g.col_out[:] = snap
