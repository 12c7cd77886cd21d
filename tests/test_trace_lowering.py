"""Stuck decreases moved down a row while the wales are joined (a95cf2f's lowering, restored).

Where several wales end side by side (a hat's tip), every wale successor of a wale end's row
neighbours can have two parents already: the decrease is stuck. The tracer now moves such a
decrease down one row at once when that mends it (``reroute.lower_decrease`` with
``tracer.STUCK_ROWS`` = 1: the end leaves its row, its parents decrease into its row), before
the other wale ends are joined again; what one row cannot mend is left to the repair pass
(shift along the row, deeper lowering, tip), as before. Measured on the bundled models and
garments, tracing the same forms (the commit message has the figures): fewer transfers and
passes where it acts, no dead end left anywhere.
"""

from __future__ import annotations

import numpy as np

from planner.guidance import guidance_forms
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.deadends import dead_ends
from planner.mesh.generate import cap
from planner.s2 import plan_s2
from planner.timefunction import harmonic_time
from planner.trace import trace_knitgraph

JOINED = " as the wales were joined "


def _hat_forms(rings: int, around: int, factor: float):
    mesh = cap(rings=rings, around=around)
    h = harmonic_time(mesh, [mesh.loops[0].id], [], [mesh.n_vertices - 1])
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths))
    res = plan_s2(mesh, oc, ow, None, P, P, time=h, restore_rounds=0)
    return mesh, h, res, P


# a family of hats rather than one: which of them end several wales side by side at the tip
# depends on S2's forms, which may change with S2 (this test is about the tracer)
HATS = [(rings, around, factor) for rings, around in ((4, 12), (5, 12), (5, 16), (6, 16),
                                                         (6, 20)) for factor in (0.2, 0.35)]


def test_hat_tips_lower_their_stuck_decreases_and_leave_no_dead_end():
    busy = 0
    for rings, around, factor in HATS:
        mesh, h, res, P = _hat_forms(rings, around, factor)
        tr = trace_knitgraph(mesh, res.sigma_c, res.sigma_w, P, P, time=h)
        lowered = [w for w in tr.warnings if JOINED in w]
        busy += len(lowered) >= 5  # several wales end side by side at the tip
        assert all("moved down 1 row(s)" in w and "(1 stitch(es) out of their rows)" in w
                   for w in lowered), lowered
        rep = check_knitgraph(tr.graph, tr.row_ends)
        assert rep.ok and rep.dead_ends == [], (rings, around, factor, rep.lines())
        assert len(dead_ends(tr.graph)) == 0
    assert busy >= 2, "no hat of the family has stuck decreases any more: widen HATS"


# (The tracer kept a running tally of increases through joins, lowerings and repairs, and
# on the (4, 12, 0.35) hat it reported one increase the graph no longer had; it counts on the
# graph now.)
def test_the_counts_the_tracer_reports_are_those_of_the_graph():
    for rings, around, factor in HATS:
        mesh, h, res, P = _hat_forms(rings, around, factor)
        tr = trace_knitgraph(mesh, res.sigma_c, res.sigma_w, P, P, time=h)
        rep = check_knitgraph(tr.graph, tr.row_ends)
        assert (rep.increases, rep.decreases) == (tr.increases, tr.decreases), \
            (rings, around, factor)
