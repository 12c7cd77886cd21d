"""S2 on helices with no course singular ends (wales that come back to their row).

On a hat (``cap``: coarse triangles round a pole) at a period a fraction of the edge length,
the Knöppel wales put several decreases in one face or a decrease above the last row round
the pole; the traced wales then turn back across the rows and make a helix whose rows are all
closed, which no course move can remove. S2 undoes the wale refinement, splits the wale
indices of size ≥ 2 into single units and, where no course index is near, moves the wale
indices on the helix's wale path one ring down; both small models must end helix-free (before
the split and the lowering they ran to the iteration limit with one helix left).
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.guidance import guidance_forms
from planner.mesh.generate import cap
from planner.s2 import plan_s2
from planner.timefunction import harmonic_time


def _hat_s2(rings: int, around: int, factor: float):
    mesh = cap(rings=rings, around=around)
    h = harmonic_time(mesh, [mesh.loops[0].id], [], [mesh.n_vertices - 1])
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths))
    res = plan_s2(mesh, oc, ow, None, P, P, time=h)
    return res, [a for e in res.log for a in e.actions]


@pytest.mark.parametrize("rings, around, factor, fix", [
    (4, 12, 0.2, "split off faces of |k_w| ≥ 2"),
    (5, 16, 0.35, "moved one ring down"),
])
def test_a_hat_at_a_fine_period_ends_helix_free(rings, around, factor, fix):
    res, actions = _hat_s2(rings, around, factor)
    assert res.helices_before >= 1
    # the helix was one with no course singular ends (the hat has no course index at all)
    assert any("no course singular ends" in a for a in actions)
    assert not np.abs(res.k_c).any()
    assert any(fix in a for a in actions), actions
    assert res.helices_after == 0 and res.check.ok, res.check.lines()
    assert np.abs(res.k_w).max() == 1  # single units only
    assert len(res.log) - 1 < 15  # it ends before the iteration limit
