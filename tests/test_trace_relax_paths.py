"""``relax_rows`` gives the same embedding, bit for bit, whether it follows the course polylines
the tracer kept (``TraceResult.course_pieces`` / ``course_chains``) or rebuilds them from the
course texture; the all-rows step equals a row-by-row step; the polylines put every node where
the tracer did (a flipped one read backwards) and the wale rows' residual is the lateral
offset minus its target."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from material import MESHES

from planner.guidance import guidance_forms
from planner.mesh.load import load_mesh
from planner.s2 import plan_s2
from planner.timefunction import harmonic_time
from planner.trace.curves import PieceArrays
from planner.trace.polylines import FlatParts
from planner.trace.relax import relax_rows
from planner.trace.relax_layout import RowLayout, RowLimits, row_layout, step_rows
from planner.trace.relax_objective import wale_edges, wale_terms
from planner.trace.relax_polylines import course_polylines, node_polylines


@pytest.fixture(scope="module")
def tube():
    """S2 on the curved 6-sided cylinder at half its median edge (open and closed rows,
    increases and decreases)."""
    mesh = load_mesh(MESHES / "curved-cylinder-9x6.obj")
    loops = sorted(mesh.loops, key=lambda lp: -lp.length)
    h = harmonic_time(mesh, [loops[0].id], [lp.id for lp in loops[1:]])
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = 0.5 * float(np.median(lengths))
    return mesh, P, plan_s2(mesh, oc, ow, None, P, P, time=h).trace


def test_kept_and_rebuilt_course_polylines_give_the_same_embedding(tube):
    mesh, P, tr = tube
    assert isinstance(tr.course_pieces, PieceArrays) and isinstance(tr.course_chains,
                                                                    FlatParts)
    assert len(tr.course_chains.counts) == tr.course_polylines == len(tr.course_line_closed)
    kept = relax_rows(mesh, tr, P, P)
    rebuilt = relax_rows(mesh, replace(tr, course_pieces=None, course_chains=None), P, P)
    assert kept.nodes_moved + kept.rows_moved > 0  # something moved: the paths were used
    for name in ("positions", "node_faces", "node_bary", "course_arc", "slide",
                 "course_surface"):
        assert np.array_equal(getattr(kept, name), getattr(rebuilt, name)), name
    assert (kept.rows_limited, kept.rows_moved, kept.nodes_moved, kept.passes,
            kept.surface) == (rebuilt.rows_limited, rebuilt.rows_moved, rebuilt.nodes_moved,
                              rebuilt.passes, rebuilt.surface)


def _step_row_by_row(rows, row_closed, Lp, s, target, gaps0, min_gap, lower, upper, line):
    """The step of ``step_rows`` written one row at a time (the reference)."""
    out, limited = s.copy(), np.zeros(len(rows), dtype=bool)
    for k, r in enumerate(rows):
        lim = []
        if len(r) > 1:
            cur, new = np.diff(s[r]), np.diff(target[r])
            if row_closed[k]:
                L = Lp[line[r[0]]]
                cur = np.append(cur, s[r[0]] + L - s[r[-1]])
                new = np.append(new, target[r[0]] + L - target[r[-1]])
            floor = np.minimum(gaps0[k], min_gap)
            bad = new < floor
            if bad.any():
                lim.append(np.min((cur[bad] - floor[bad]) / (cur[bad] - new[bad])))
        if target[r[0]] < lower[k]:
            lim.append((s[r[0]] - lower[k]) / (s[r[0]] - target[r[0]]))
        if target[r[-1]] > upper[k]:
            lim.append((upper[k] - s[r[-1]]) / (target[r[-1]] - s[r[-1]]))
        t = float(np.clip(min(lim), 0.0, 1.0)) if lim else 1.0
        limited[k] = t < 1.0
        out[r] = s[r] + t * (target[r] - s[r])
    return out, limited


@pytest.mark.parametrize("seed", range(8))
def test_step_of_all_rows_equals_the_row_by_row_step(seed):
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 9, 40)
    ids = rng.permutation(int(sizes.sum()))
    rows = np.split(ids, np.cumsum(sizes)[:-1])
    closed = rng.random(len(rows)) < 0.5
    Lp = sizes * rng.uniform(0.8, 1.2, len(rows))
    line = np.empty(len(ids), dtype=np.int64)
    s = np.empty(len(ids))
    for k, r in enumerate(rows):
        line[r] = k
        s[r] = np.sort(rng.uniform(0.0, Lp[k], len(r)))
    target = s + rng.normal(0.0, 0.6, len(s))  # large moves: many rows hit a limit
    gaps0 = []
    for k, r in enumerate(rows):
        g = np.diff(s[r])
        gaps0.append(np.append(g, s[r[0]] + Lp[k] - s[r[-1]]) if closed[k] and len(r) > 1
                     else g)
    lower = np.where(closed, -np.inf, [min(s[r[0]], 0.01) for r in rows])
    upper = np.where(closed, np.inf, [max(s[r[-1]], Lp[k] - 0.01) for k, r in enumerate(rows)])
    ref = _step_row_by_row(rows, closed, Lp, s, target, gaps0, 0.05, lower, upper, line)
    # row k lies on polyline k, so the per-row closed flags are the per-polyline ones
    layout = RowLayout(tuple(rows), line, closed, Lp, s)
    assert np.array_equal(layout.row_closed, closed)
    limits = RowLimits(tuple(np.minimum(g, 0.05) for g in gaps0), lower, upper)
    got = step_rows(layout, limits, s, target)
    assert np.array_equal(got.arcs, ref[0]) and np.array_equal(got.limited, ref[1])
    assert 0 < ref[1].sum() < len(rows)  # some rows limited, some not


def test_polylines_put_every_node_where_the_tracer_did(tube):
    mesh, P, tr = tube
    curves, line = node_polylines(course_polylines(mesh, tr), tr, P)
    face, bary, p, tan = curves.at(line, np.asarray(tr.course_arc))
    assert np.abs(p - tr.graph.positions).max() <= 1e-6 * P
    assert np.allclose(np.linalg.norm(tan, axis=1), 1.0)
    assert np.allclose(bary.sum(axis=1), 1.0) and bary.min() >= -1e-12
    # the tracer's arc s on a flipped polyline is the rebuilt arc L − s, walked backwards
    L = curves.total[line]
    s = np.asarray(tr.course_arc)
    _, _, pr, tr_ = curves.at_rebuilt(line, np.where(curves.flip[line], L - s, s))
    assert np.array_equal(pr, p)
    assert np.array_equal(np.where(curves.flip[line][:, None], -tr_, tr_), tan)


def test_wale_rows_residual_is_the_lateral_offset_minus_its_target(tube):
    mesh, P, tr = tube
    curves, line = node_polylines(course_polylines(mesh, tr), tr, P)
    layout = row_layout(tr.graph, line, np.asarray(tr.course_arc, dtype=float), curves.closed,
                        curves.total, P)
    wales = wale_edges(tr.graph)
    assert len(wales.ends) and set(np.unique(wales.offsets)) <= {-0.5, 0.0, 0.5}
    _, _, p, tan = curves.at(line, layout.wrap(layout.s0) * P)
    terms = wale_terms(wales, p / P, tan, layout.s0)
    u, v = wales.ends[:, 0], wales.ends[:, 1]
    t = tan[u] + tan[v]
    t /= np.linalg.norm(t, axis=1)[:, None]
    offset = np.einsum("ij,ij->i", (p[v] - p[u]) / P, t)
    assert np.allclose(terms.matrix @ layout.s0 - terms.rhs, offset - wales.offsets,
                       atol=1e-12)
