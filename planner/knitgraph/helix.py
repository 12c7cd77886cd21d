"""Helix detection on a knit graph (helix-free stripes §3.2.3, planner-math §6).

Definition used (AutoKnit's, the one its tracer needs): rows are the connected components of
course links; contract each row to a point and let every wale edge u→v give an arc
row(u)→row(v). The graph is **helix-free iff this row digraph has no self-loop and no directed
cycle**. A self-loop is a wale line that meets the same row twice (the paper's "sequence of wale
edges between two nodes of one row"); a longer cycle runs through several rows.

Each helix is reported with the rows involved, one wale path that closes the cycle (a list of
wale edges ``(u, v)``; consecutive edges are joined along rows), and, when the caller passes the
stripe-level origin of the rows (``row_ends``: for each row the singular faces where its
course level set is born and dies, ``-1`` where the row is closed or ends on the boundary), the
faces where the helical stripe is born and dies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from planner.knitgraph.graph import NONE, KnitGraph, order_places


@dataclass
class Helix:
    """One strongly connected group of rows in the row digraph (or a row feeding itself)."""

    rows: list[int]  # row ids (numbering of ``KnitGraph.rows()``)
    wale_path: list[tuple[int, int]]  # wale edges (u, v) realising one directed cycle
    nodes: int  # number of knit-graph nodes on the rows involved
    birth_faces: list[int] = field(default_factory=list)  # singular faces where rows start
    death_faces: list[int] = field(default_factory=list)  # singular faces where rows end

    def describe(self) -> str:
        path = " ".join(f"{u}->{v}" for u, v in self.wale_path[:8])
        if len(self.wale_path) > 8:
            path += " ..."
        text = (f"helix through row(s) {self.rows} ({self.nodes} nodes); wale path {path}")
        if self.birth_faces or self.death_faces:
            text += (f"; stripe born at face(s) {self.birth_faces}, dies at face(s) "
                     f"{self.death_faces}")
        return text


def row_digraph(graph: KnitGraph, row_of: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """(row_of (n,), arcs (m, 2) row → row, one per wale edge, duplicates kept)."""
    if row_of is None:
        row_of = row_numbers(graph)[0]
    w = graph.wale_edges()
    return row_of, np.column_stack([row_of[w[:, 0]], row_of[w[:, 1]]]) if len(w) else \
        np.zeros((0, 2), dtype=np.int64)


def find_helices(graph: KnitGraph, row_ends: list[tuple[int, int]] | None = None,
                 rows: tuple[np.ndarray, np.ndarray] | None = None) -> list[Helix]:
    """Every self-loop and every strongly connected group (> 1 row) of the row digraph.

    ``row_ends[r] = (birth_face, death_face)`` for row r (``-1`` for none), as returned by the
    tracer, adds where each helical stripe starts and ends. ``rows``: ``row_numbers(graph)``
    when the caller has it already (the numbering of ``KnitGraph.rows()``)."""
    row_of, sizes_r = row_numbers(graph) if rows is None else rows
    wale = graph.wale_edges()
    nr = len(sizes_r)
    if nr == 0 or len(wale) == 0:
        return []
    a, b = row_of[wale[:, 0]], row_of[wale[:, 1]]
    adj = sp.csr_matrix((np.ones(len(wale)), (a, b)), shape=(nr, nr))
    ncomp, label = connected_components(adj, directed=True, connection="strong")
    sizes = np.bincount(label, minlength=ncomp)
    # components that are helices: more than one row, or one row with a wale edge to itself
    helical = sizes > 1
    helical[label[a[a == b]]] = True
    members_of = np.flatnonzero(helical[label])  # rows in ascending order
    groups: dict[int, list[int]] = {}
    for r, c in zip(members_of.tolist(), label[members_of].tolist(), strict=True):
        groups.setdefault(c, []).append(r)
    # arcs inside a helical component, in wale-edge order (the only ones the cycle search uses)
    inside = np.flatnonzero((label[a] == label[b]) & helical[label[a]])
    out: dict[int, list[tuple[int, int, int]]] = {}
    for ru, rv, u, v in zip(a[inside].tolist(), b[inside].tolist(), wale[inside, 0].tolist(),
                            wale[inside, 1].tolist(), strict=True):
        out.setdefault(ru, []).append((rv, u, v))
    helices = []
    for comp in sorted(groups, key=lambda c: groups[c][0]):
        members = groups[comp]
        path = _cycle_in_group(set(members), out)
        h = Helix(rows=members, wale_path=path, nodes=int(sizes_r[members].sum()))
        if row_ends is not None:
            h.birth_faces = sorted({row_ends[r][0] for r in members if row_ends[r][0] >= 0})
            h.death_faces = sorted({row_ends[r][1] for r in members if row_ends[r][1] >= 0})
        helices.append(h)
    return helices


def row_numbers(graph: KnitGraph) -> tuple[np.ndarray, np.ndarray]:
    """((n,) row of every node, (R,) nodes per row), numbered as ``KnitGraph.rows()``: open
    chains by their first node (no row_in), then cycles by their smallest id.

    With mutual row links (every check that reaches the helix test has them) a row is a
    connected component of the row links, so this needs no walk; otherwise it falls back to
    ``KnitGraph.row_order``, whose walk defines the numbering."""
    n = graph.n
    ids = np.arange(n)
    ro, ri = graph.row_out, graph.row_in
    has_o, has_i = ro != NONE, ri != NONE
    if not (np.array_equal(ri[ro[has_o]], ids[has_o])
            and np.array_equal(ro[ri[has_i]], ids[has_i])):
        order, lengths = graph.row_order()
        return order_places(n, order, lengths)[0], lengths
    links = sp.csr_matrix((np.ones(int(has_o.sum())), (ids[has_o], ro[has_o])), shape=(n, n))
    ncomp, comp = connected_components(links, directed=False)
    # a chain's first node is its only node without row_in; a cycle has none and takes its
    # smallest id; chains come first
    first = np.full(ncomp, n, dtype=np.int64)
    np.minimum.at(first, comp[~has_i], ids[~has_i])
    is_cycle = first == n
    smallest = np.full(ncomp, n, dtype=np.int64)
    np.minimum.at(smallest, comp, ids)
    key = np.where(is_cycle, smallest, first)
    number = np.empty(ncomp, dtype=np.int64)
    number[np.lexsort((key, is_cycle))] = np.arange(ncomp)
    row_of = number[comp]
    return row_of, np.bincount(row_of, minlength=ncomp)


def _cycle_in_group(members: set[int], out: dict[int, list[tuple[int, int, int]]]
                    ) -> list[tuple[int, int]]:
    """One directed cycle of rows inside a strongly connected group, as wale edges
    (``out[row]`` lists the arcs ``(row', u, v)`` that stay inside the group)."""
    start = min(members)
    for rv, u, v in out.get(start, []):
        if rv == start:
            return [(u, v)]
    # BFS from start back to start over the row digraph restricted to the group
    prev: dict[int, tuple[int, int, int]] = {}
    frontier = [start]
    seen = {start}
    while frontier:
        nxt = []
        for r in frontier:
            for rv, u, v in out.get(r, []):
                if rv == start:
                    path = [(u, v)]
                    cur = r
                    while cur != start:
                        pr, pu, pv = prev[cur]
                        path.append((pu, pv))
                        cur = pr
                    return path[::-1]
                if rv not in seen:
                    seen.add(rv)
                    prev[rv] = (r, u, v)
                    nxt.append(rv)
        frontier = nxt
    return []
