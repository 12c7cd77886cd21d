"""The records and steps of the row relaxation (``planner.trace.relax_*``) keep the identities
their module docstrings state: the step never leaves the row limits and the even-spacing rows
vanish on evenly spaced rows; ``RelaxParams`` refuses bad values by name. (The identities that
need a trace, on polylines and wale rows, are in ``test_trace_relax_paths``.)"""

from __future__ import annotations

import numpy as np
import pytest

from planner.trace.relax_layout import RowLayout, row_limits, step_rows
from planner.trace.relax_objective import spacing_terms
from planner.trace.relax_params import RelaxError, RelaxParams


def _random_rows(rng, n_rows: int = 30):
    """Rows of 1–8 nodes on their own polylines (about half closed), arcs sorted in [0, L]."""
    sizes = rng.integers(1, 9, n_rows)
    ids = rng.permutation(int(sizes.sum()))
    rows = tuple(np.split(ids, np.cumsum(sizes)[:-1]))
    closed = rng.random(n_rows) < 0.5
    length = sizes * rng.uniform(0.8, 1.2, n_rows)
    line = np.empty(len(ids), dtype=np.int64)
    s = np.empty(len(ids))
    for k, r in enumerate(rows):
        line[r] = k
        s[r] = np.sort(rng.uniform(0.0, length[k], len(r)))
    return RowLayout(rows, line, closed, length, s)


@pytest.mark.parametrize("seed", range(6))
def test_repeated_steps_never_leave_the_row_limits(seed):
    rng = np.random.default_rng(seed)
    layout = _random_rows(rng)
    limits = row_limits(layout, min_gap=0.05, end_margin=0.01)
    s, limited = layout.s0, np.zeros(len(layout.rows), dtype=bool)
    for _ in range(5):  # wild targets from wherever the last step stopped
        step = step_rows(layout, limits, s, s + rng.normal(0.0, 0.8, len(s)))
        s, limited = step.arcs, limited | step.limited
        for k, r in enumerate(layout.rows):
            gaps = np.diff(s[r])
            if layout.row_closed[k] and len(r) > 1:
                gaps = np.append(gaps, s[r[0]] + layout.length[k] - s[r[-1]])
            assert np.all(gaps >= limits.floors[k] - 1e-12), k
            if not layout.row_closed[k]:
                assert limits.lower[k] - 1e-12 <= s[r[0]]
                assert s[r[-1]] <= limits.upper[k] + 1e-12
    assert limited.any()  # the limits were exercised


def test_the_traced_arcs_satisfy_their_own_limits_and_a_step_to_them_is_free():
    layout = _random_rows(np.random.default_rng(11))
    limits = row_limits(layout, min_gap=0.05, end_margin=0.01)
    step = step_rows(layout, limits, layout.s0, layout.s0)
    assert np.array_equal(step.arcs, layout.s0) and not step.limited.any()
    assert np.all(limits.lower[~layout.row_closed] <= 0.01)
    assert np.all(np.isinf(limits.lower[layout.row_closed]))


def test_even_spacing_rows_vanish_on_evenly_spaced_rows():
    rng = np.random.default_rng(3)
    layout = _random_rows(rng)
    even = np.empty_like(layout.s0)
    for k, r in enumerate(layout.rows):  # closed: L / N apart from any start; open: 1 apart
        gap = layout.length[k] / len(r) if layout.closed[k] else 1.0
        even[r] = rng.uniform(-3.0, 3.0) + gap * np.arange(len(r))
    terms = spacing_terms(layout)
    expected = sum(len(r) if layout.closed[k] else len(r) - 1
                   for k, r in enumerate(layout.rows) if len(r) > 1)
    assert terms.matrix.shape == (expected, len(even))
    assert np.allclose(terms.matrix @ even - terms.rhs, 0.0, atol=1e-12)
    # and a displaced node shows up in exactly the rows of its own edges
    moved = even.copy()
    node = layout.rows[int(np.argmax([len(r) for r in layout.rows]))][1]
    moved[node] += 0.25
    hit = np.abs(terms.matrix @ moved - terms.rhs) > 1e-12
    assert hit.sum() == 2 and np.allclose(np.abs((terms.matrix @ moved - terms.rhs)[hit]), 0.25)


@pytest.mark.parametrize("bad, message", [
    ({"period_w": 0.0}, "period_w = 0.0 must be a positive number"),
    ({"min_gap": float("nan")}, "min_gap = nan must be a positive number"),
    ({"max_slide": -1.0}, "max_slide = -1.0 must be a positive number of P_w"),
    ({"end_margin": -0.1}, "end_margin = -0.1 must be a number ≥ 0"),
    ({"wale_weights": ()}, "wale_weights = () must be one or more numbers ≥ 0"),
    ({"steps": 0}, "steps = 0 must be a whole number ≥ 1"),
])
def test_params_refuse_bad_values_by_name(bad, message):
    with pytest.raises(RelaxError, match=message.replace("(", r"\(").replace(")", r"\)")):
        RelaxParams(**({"period_c": 1.0, "period_w": 1.0} | bad))
    ok = RelaxParams(1.0, 1.0, wale_weights=[0.1, 1.0], nudges=[0.1])
    assert ok.wale_weights == (0.1, 1.0) and ok.nudges == (0.1,)
