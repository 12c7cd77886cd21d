"""S2 on helices with no course singular ends (wales that come back to their row).

The situation, built directly: a hat (``cap``: coarse triangles round a pole, no course
index anywhere) at a period a fraction of the edge length. Knöppel's wale start then puts
several decreases in one face (|k_w| ≥ 2) or decreases above the last row round the pole
(checked below on S2's own start, before any trace); the wales of such faces turn back across
the closed rows, a helix no course move can remove. S2 must end helix-free there by its
endless-helix handling: undo the wale refinement, split the wale indices of size ≥ 2 into
single units, move the wale units on the helix's wale path a ring down or up.

Which of the hats trace helical at first depends on how the tracer links wale ends (a95cf2f:
moving stuck decreases down a row made one of them helix-free), so the test does not pin one
hat: every hat of the family whose first trace has such a helix must end helix-free through
that handling, and at least two of them must show the situation at all (the family is wide
enough for the three tracers measured: the one before issue 16, the one with its one-row
lowering of stuck decreases, and a95cf2f's parent's lowering of up to 6 rows).
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.guidance import guidance_forms
from planner.mesh.generate import cap
from planner.s2 import plan_s2
from planner.timefunction import harmonic_time

# (rings, around, period / median edge)
HATS = [(4, 12, 0.2), (4, 16, 0.2), (4, 16, 0.3), (5, 16, 0.35), (6, 16, 0.25), (5, 12, 0.3)]


def _hat(rings: int, around: int, factor: float):
    mesh = cap(rings=rings, around=around)
    h = harmonic_time(mesh, [mesh.loops[0].id], [], [mesh.n_vertices - 1])
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    return mesh, h, oc, ow, factor * float(np.median(lengths))


@pytest.fixture(scope="module")
def runs():
    """Per hat: (Knöppel start without refinement or iterations, the full S2 run)."""
    out = {}
    for hat in HATS:
        mesh, h, oc, ow, P = _hat(*hat)
        start = plan_s2(mesh, oc, ow, None, P, P, time=h, max_iterations=0, refine_rounds=0,
                        restore_rounds=0)
        out[hat] = (start, plan_s2(mesh, oc, ow, None, P, P, time=h))
    return out


def _actions(res) -> list[str]:
    return [a for e in res.log for a in e.actions]


def test_the_hats_start_with_a_wale_index_of_two_or_more(runs):
    """The situation S2's handling is for, on S2's own start (no trace involved): no course
    index at all, and Knöppel wale indices of size ≥ 2 on every hat."""
    for hat, (start, _) in runs.items():
        assert not np.abs(start.k_c).any(), hat
        assert np.abs(start.k_w).max() >= 2, hat


def test_every_endless_helix_of_the_hats_is_eliminated(runs):
    met = []
    for hat, (_, res) in runs.items():
        actions = _actions(res)
        if not any("no course singular ends" in a for a in actions):
            # this tracer traced the hat helix-free, or its helices had course ends (none:
            # the hat has no course index): nothing of the endless handling to check here
            assert res.helices_after == 0 and res.check.ok, (hat, res.check.lines())
            continue
        met.append(hat)
        assert res.helices_before >= 1, hat
        assert not np.abs(res.k_c).any(), hat  # no course move was made or needed
        assert res.helices_after == 0 and res.check.ok, (hat, res.check.lines(), actions)
        assert len(res.log) - 1 < 15, hat  # it ends before the iteration limit
    assert len(met) >= 2, f"only {met} of the hats trace an endless helix: widen HATS"


def test_the_split_into_single_units_is_met(runs):
    """Where undoing the refinement is not enough (the Knöppel wales themselves hold faces of
    |k_w| ≥ 2 that bend wales back), S2 splits them: logged on at least one hat, and every
    hat with a split ends with single units only."""
    split = [hat for hat, (_, res) in runs.items()
             if any("split off faces of |k_w| ≥ 2" in a for a in _actions(res))]
    assert split, "no hat needed the split: widen HATS"
    for hat in split:
        start, res = runs[hat]
        assert np.abs(start.k_w).max() >= 2 and np.abs(res.k_w).max() == 1, hat
