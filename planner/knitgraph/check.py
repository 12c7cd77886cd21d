"""Knittability check of a knit graph (AutoKnit's tracer rules, autoknit-and-stripes.md §1.3).

A graph is knittable here when:

1. every link is mutual (``a.row_out = b ⇔ b.row_in = a``; ``b ∈ a.col_out ⇔ a ∈ b.col_in``), no
   node links to itself, the two entries of a col pair are distinct and a present entry comes
   first (so ≤ 1 row in/out and ≤ 2 col in/out, by the record's shape);
2. every row (connected component of row links) is a simple cycle or an open chain;
3. where a node has two col_out (an increase) or two col_in (a decrease) in the same row, slot 0
   is the one earlier along the row direction;
4. wale edges join different rows and the row digraph is a DAG (``planner.knitgraph.helix``);
5. no dead ends: every node of a row that goes on has a wale child
   (``planner.knitgraph.deadends``);
6. not degenerate: some node, and at least two rows joined by a wale link
   (``planner.knitgraph.degenerate``).

``check_knitgraph`` never raises on a bad graph: it lists every problem in the report, so one
run shows everything to fix. ``CheckReport.ok`` is the verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.knitgraph.deadends import dead_ends
from planner.knitgraph.degenerate import degenerate_cause
from planner.knitgraph.graph import NONE, KnitGraph, order_places
from planner.knitgraph.helix import Helix, find_helices


@dataclass
class Problem:
    kind: str  # "link", "slot", "row", "helix"
    node: int  # a node to look at (-1 for none)
    message: str


@dataclass
class CheckReport:
    nodes: int
    rows: int
    closed_rows: int
    open_rows: int
    increases: int
    decreases: int
    problems: list[Problem] = field(default_factory=list)
    helices: list[Helix] = field(default_factory=list)
    # nodes with no wale child in a row that goes on (rule 5), with the row of each
    dead_ends: list[int] = field(default_factory=list)
    dead_end_rows: list[int] = field(default_factory=list)
    degenerate: str | None = None  # why the graph is too small to knit (rule 6)

    @property
    def ok(self) -> bool:
        return (not self.problems and not self.helices and not self.dead_ends
                and self.degenerate is None)

    def lines(self, limit: int = 20) -> list[str]:
        """Human-readable summary, then at most ``limit`` problems and every helix."""
        head = (f"{self.nodes} nodes, {self.rows} rows ({self.closed_rows} closed, "
                f"{self.open_rows} open), {self.increases} increases, {self.decreases} "
                f"decreases: " + ("knittable" if self.ok else "NOT knittable"))
        out = [head]
        if self.degenerate:
            out.append(f"  degenerate: {self.degenerate}")
        for p in self.problems[:limit]:
            out.append(f"  {p.kind}: node {p.node}: {p.message}")
        if len(self.problems) > limit:
            out.append(f"  ... and {len(self.problems) - limit} more problems")
        for h in self.helices:
            out.append("  helix: " + h.describe())
        if self.dead_ends:
            shown = ", ".join(f"{v} (row {r})" for v, r in
                              zip(self.dead_ends[:limit], self.dead_end_rows, strict=False))
            more = f" and {len(self.dead_ends) - limit} more" if len(self.dead_ends) > limit \
                else ""
            out.append(f"  dead ends: {len(self.dead_ends)} node(s) with no wale child in a "
                       f"row that goes on (a dropped stitch; re-plan, or link each to a node "
                       f"above): node {shown}{more}")
        return out

    def to_dict(self) -> dict:
        return {
            "ok": self.ok, "nodes": self.nodes, "rows": self.rows,
            "closed_rows": self.closed_rows, "open_rows": self.open_rows,
            "increases": self.increases, "decreases": self.decreases,
            "problems": [{"kind": p.kind, "node": p.node, "message": p.message}
                         for p in self.problems],
            "helices": [{"rows": h.rows, "nodes": h.nodes,
                         "wale_path": [list(e) for e in h.wale_path],
                         "birth_faces": h.birth_faces, "death_faces": h.death_faces}
                        for h in self.helices],
            "dead_ends": list(self.dead_ends), "dead_end_rows": list(self.dead_end_rows),
            "degenerate": self.degenerate,
        }


def check_knitgraph(graph: KnitGraph, row_ends: list[tuple[int, int]] | None = None
                    ) -> CheckReport:
    """Check every rule of the module docstring; ``row_ends`` (from the tracer) lets helix
    reports name the singular faces where each helical stripe is born and dies."""
    problems = link_problems(graph)
    link_ok = not problems
    order, lengths = graph.row_order() if link_ok else (np.zeros(0, np.int64),) * 2
    ends = np.cumsum(lengths)
    rows = [order[e - m:e].tolist() for e, m in zip(ends.tolist(), lengths.tolist(),
                                                    strict=True)]
    closed = int(np.sum((lengths > 1) & (graph.row_out[order[ends - 1]]
                                         == order[ends - lengths]))) if len(rows) else 0
    if link_ok:
        problems += _row_problems(graph, rows)
        problems += _slot_problems(graph, *order_places(graph.n, order, lengths))
    row_id = order_places(graph.n, order, lengths)[0]
    helices = find_helices(graph, row_ends, (row_id, lengths)) if not problems else []
    dead: list[int] = []
    dead_rows: list[int] = []
    if not problems:
        dead = dead_ends(graph, row_id).tolist()
        dead_rows = row_id[dead].tolist()
    n_inc = int(np.sum((graph.col_out != NONE).sum(axis=1) == 2))
    n_dec = int(np.sum((graph.col_in != NONE).sum(axis=1) == 2))
    return CheckReport(graph.n, len(rows), closed, len(rows) - closed, n_inc, n_dec,
                       problems, helices, dead, dead_rows,
                       degenerate_cause(graph, lengths) if link_ok else None)


def link_problems(g: KnitGraph) -> list[Problem]:
    """Rule 1 on every node, in node order (only the suspects need the per-node look)."""
    return [p for i in _suspect_nodes(g).tolist() for p in node_link_problems(g, i)]


def node_link_problems(g: KnitGraph, i: int) -> list[Problem]:
    """Rule 1 at node i: self links, non-mutual links, col pairs in the wrong form."""
    out: list[Problem] = []
    j = int(g.row_out[i])
    if j == i or g.row_in[i] == i:
        out.append(Problem("link", i, "row link to itself"))
    if j != NONE and g.row_in[j] != i:
        out.append(Problem("link", i, f"row_out = {j} but node {j} has row_in = "
                                      f"{int(g.row_in[j])} (not mutual)"))
    j = int(g.row_in[i])
    if j != NONE and g.row_out[j] != i:
        out.append(Problem("link", i, f"row_in = {j} but node {j} has row_out = "
                                      f"{int(g.row_out[j])} (not mutual)"))
    for name, mine, theirs in (("col_out", g.col_out, g.col_in),
                               ("col_in", g.col_in, g.col_out)):
        a, b = int(mine[i, 0]), int(mine[i, 1])
        if a == NONE and b != NONE:
            out.append(Problem("slot", i, f"{name} slot 0 empty but slot 1 = {b}"))
        if a != NONE and a == b:
            out.append(Problem("link", i, f"{name} holds {a} twice"))
        for j in (a, b):
            if j == i:
                out.append(Problem("link", i, f"{name} links the node to itself"))
            elif j != NONE and i not in theirs[j]:
                other = "col_in" if name == "col_out" else "col_out"
                out.append(Problem("link", i, f"{name} holds {j} but node {j} has {other} "
                                              f"= {list(map(int, theirs[j]))} (not mutual)"))
    return out


def _suspect_nodes(g: KnitGraph) -> np.ndarray:
    """Ids of the nodes that break a rule of ``link_problems`` (vectorised; a superset is
    fine, since ``link_problems`` re-checks each one, but no offender may be missed)."""
    ids = np.arange(g.n)
    bad = (g.row_out == ids) | (g.row_in == ids)
    for mine, other in ((g.row_out, g.row_in), (g.row_in, g.row_out)):
        has = mine != NONE
        bad[has] |= other[mine[has]] != ids[has]
    for mine, theirs in ((g.col_out, g.col_in), (g.col_in, g.col_out)):
        a, b = mine[:, 0], mine[:, 1]
        bad |= ((a == NONE) & (b != NONE)) | ((a != NONE) & (a == b))
        for j in (a, b):
            has = j != NONE
            bad[has] |= (j[has] == ids[has]) | ((theirs[j[has], 0] != ids[has])
                                                & (theirs[j[has], 1] != ids[has]))
    return np.flatnonzero(bad)


def _row_problems(g: KnitGraph, rows: list[list[int]]) -> list[Problem]:
    out = []
    for row in rows:
        tail = int(g.row_out[row[-1]])
        if tail not in (NONE, row[0]):
            out.append(Problem("row", row[0], f"row starting at node {row[0]} is neither a "
                                              f"simple cycle nor an open chain"))
    return out


def _slot_problems(g: KnitGraph, row_id: np.ndarray, pos: np.ndarray) -> list[Problem]:
    out = []
    for name, arr in (("col_out", g.col_out), ("col_in", g.col_in)):
        both = np.flatnonzero((arr != NONE).all(axis=1))
        first, second = arr[both, 0], arr[both, 1]
        bad = (row_id[first] == row_id[second]) & ~earlier_along_rows(g, first, second, pos)
        for i, a, b in zip(both[bad].tolist(), first[bad].tolist(), second[bad].tolist(),
                           strict=True):
            out.append(Problem("slot", i, f"{name} = [{a}, {b}] but {b} comes before "
                                          f"{a} along the row (slot 0 must be earlier)"))
    return out


def earlier_along_row(g: KnitGraph, a: int, b: int, pos: np.ndarray) -> bool:
    """Whether a comes before b along their common row (adjacent nodes decide across the
    seam of a closed row; otherwise the row order of ``KnitGraph.rows()``)."""
    if g.row_out[a] == b:
        return True
    if g.row_out[b] == a:
        return False
    return bool(pos[a] < pos[b])


def earlier_along_rows(g: KnitGraph, a: np.ndarray, b: np.ndarray, pos: np.ndarray
                       ) -> np.ndarray:
    """``earlier_along_row`` of every pair (a[m], b[m]), as a bool array."""
    return (g.row_out[a] == b) | ((g.row_out[b] != a) & (pos[a] < pos[b]))
