"""Course order for the yarn: which knit-graph row is knit when, and where a yarn starts.

Rows are ``KnitGraph.rows()`` (closed cycles = courses in the round, open chains = short rows
or flat courses). A row can be knit once every row below it (the sources of its wale links) is
done; the graph must be knittable (``planner.knitgraph.check``), in particular helix-free, so
such an order exists (a helix shows as rows that never become ready, and is refused). The
order follows the yarn like AutoKnit's tracer: after a row, go up to a row it feeds that is
ready (short rows first, so a heel is knit as one stack), otherwise the yarn ends and the next
yarn starts on the row made ready most recently (so one branch is finished before the next is
started and few tubes wait on the bed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitgraph.helix import find_helices
from planner.schedule.errors import HelixError, ScheduleError


@dataclass
class RowInfo:
    nodes: list[int]  # in row order (row_out direction)
    closed: bool
    parents: set[int]  # rows below (sources of wale links into this row)
    children: set[int]  # rows above


@dataclass
class RowStep:
    row: int
    new_yarn: bool  # the yarn of the previous step does not continue into this row
    deferred: bool = False  # a small row knit just before its child row (see yarn_order)


def links_sound(g: KnitGraph, rows: list[list[int]]) -> bool:
    """Vectorised test of the link and slot rules of ``planner.knitgraph.check`` (mutual links,
    no self links, distinct col pairs filled from slot 0, slot 0 earlier along the row). When
    it fails, the full check runs to say what is wrong."""
    n = g.n
    idx = np.arange(n)
    for a, b in ((g.row_out, g.row_in), (g.row_in, g.row_out)):
        has = a >= 0
        if (a == idx).any() or (b[a[has]] != idx[has]).any():
            return False
    for mine, theirs in ((g.col_out, g.col_in), (g.col_in, g.col_out)):
        s0, s1 = mine[:, 0], mine[:, 1]
        if ((s0 < 0) & (s1 >= 0)).any() or ((s0 >= 0) & (s0 == s1)).any():
            return False
        src, slot = np.nonzero(mine >= 0)
        dst = mine[src, slot]
        if (dst == src).any() or not (theirs[dst] == src[:, None]).any(axis=1).all():
            return False
    pos = np.empty(n, dtype=np.int64)
    row_id = np.empty(n, dtype=np.int64)
    for r, row in enumerate(rows):
        pos[row] = np.arange(len(row))
        row_id[row] = r
    for arr in (g.col_out, g.col_in):
        both = np.nonzero((arr >= 0).all(axis=1))[0]
        a, b = arr[both, 0], arr[both, 1]
        same = row_id[a] == row_id[b]
        a, b = a[same], b[same]
        earlier = (g.row_out[a] == b) | ((g.row_out[b] != a) & (pos[a] < pos[b]))
        if not earlier.all():
            return False
    return True


def row_infos(graph: KnitGraph) -> tuple[list[RowInfo], list[int]]:
    """Rows with their wale neighbours, and the row of every node; refuses unknittable graphs
    (helices first, with the helix named; then any other rule of ``check_knitgraph``)."""
    rows = graph.rows()
    if not links_sound(graph, rows):
        report = check_knitgraph(graph)
        if report.helices:
            raise _helix_error(graph)
        if not report.ok:
            lines = report.lines(limit=3)
            raise ScheduleError("knit graph is not knittable: " + "; ".join(lines[1:]))
    row_of = [0] * graph.n
    for r, row in enumerate(rows):
        for i in row:
            row_of[i] = r
    infos = [RowInfo(row, len(row) > 1 and graph.row_out[row[-1]] == row[0], set(), set())
             for row in rows]
    w = graph.wale_edges()
    rw = np.asarray(row_of)[w] if len(w) else np.zeros((0, 2), dtype=np.int64)
    for ru, rv in set(zip(rw[:, 0].tolist(), rw[:, 1].tolist(), strict=True)):
        infos[rv].parents.add(ru)
        infos[ru].children.add(rv)
    return infos, row_of


def _helix_error(graph: KnitGraph) -> HelixError:
    helices = find_helices(graph)
    what = helices[0].describe() if helices else "rows wait on each other through wale links"
    return HelixError(f"knit graph has a helix, so no course order exists: {what}. Re-plan "
                      "with helix elimination (the stripes must be helix-free)")


#: an open row of at most this many nodes is a *small* row: never knit on a yarn of its own
SMALL_ROW = 3


def yarn_order(infos: list[RowInfo], graph: KnitGraph) -> list[RowStep]:
    """Every row once, each after its parent rows (see the module docstring). Rows left
    waiting on each other are a helix (the row digraph has a cycle): refused with the helix
    named by ``planner.knitgraph.helix``.

    A small row (an open row of at most ``SMALL_ROW`` nodes with a row above it, e.g. a lone
    node cast on to start a wale, or a short row of two or three stitches beside a split) is
    *deferred*: it is knit just before the first of its child rows, by the yarn that goes on
    into that row, so it is never knit on a yarn of its own (a yarn end to weave in for two
    or three stitches, and a yarn that starts or ends far from where the next row needs it)."""
    waiting = [len(info.parents) for info in infos]
    done = [False] * len(infos)
    deferred: set[int] = set()  # small rows waiting to go just before a child row
    stack: list[int] = []
    order: list[RowStep] = []
    last: int | None = None

    def small(r: int) -> bool:
        info = infos[r]
        return not info.closed and len(info.nodes) <= SMALL_ROW and bool(info.children)

    def ready(r: int) -> None:  # every parent row of r is done (or deferred)
        if small(r):
            deferred.add(r)
            release(r)
        else:
            stack.append(r)

    def release(r: int) -> None:  # r is done (or deferred): its children wait on it no more
        for c in sorted(infos[r].children, reverse=True):
            waiting[c] -= 1
            if waiting[c] == 0:
                ready(c)

    def emit_deferred_below(r: int, new_yarn: bool) -> bool:
        for d in sorted(p for p in infos[r].parents if p in deferred and not done[p]):
            new_yarn = emit_deferred_below(d, new_yarn)
            done[d] = True
            order.append(RowStep(d, new_yarn, deferred=True))
            new_yarn = False
        return new_yarn

    for r in range(len(infos) - 1, -1, -1):
        if waiting[r] == 0:
            ready(r)
    while stack or last is not None:
        nxt = None
        if last is not None:
            cands = [c for c in infos[last].children
                     if waiting[c] == 0 and not done[c] and c not in deferred]
            if cands:
                nxt = min(cands, key=lambda c: (infos[c].closed, len(infos[c].nodes), c))
        new_yarn = nxt is None
        if nxt is None:
            while stack and done[stack[-1]]:
                stack.pop()
            if not stack:
                break
            nxt = stack.pop()
        # the deferred small rows below this row (and theirs) go first, on its yarn
        new_yarn = emit_deferred_below(nxt, new_yarn)
        done[nxt] = True
        order.append(RowStep(nxt, new_yarn))
        release(nxt)
        last = nxt
    for d in sorted(deferred):  # small rows whose child rows were never knit
        if not done[d]:
            emit_deferred_below(d, True)
            done[d] = True
            order.append(RowStep(d, True))
    if len(order) != len(infos):
        raise _helix_error(graph)
    return order


def node_degrees(graph: KnitGraph) -> tuple[list[list[int]], list[list[int]]]:
    """(parents, children) of every node as plain lists (slot order kept)."""
    parents = [[j for j in pair if j != NONE] for pair in graph.col_in.tolist()]
    children = [[j for j in pair if j != NONE] for pair in graph.col_out.tolist()]
    return parents, children
