"""Level-set tracing on exact cylinder forms: counts, orientation, texture identities, errors."""

from __future__ import annotations

import numpy as np
import pytest

from planner.dec import d0, d1
from planner.knitgraph.check import check_knitgraph
from planner.mesh.generate import cylinder
from planner.trace import TraceError, trace_knitgraph
from planner.trace.texture import integrate


def exact_forms(mesh, height, radius, pc, pw):
    """σ_c = d0(z·s) with tight boundaries (top at α = P_c(K + ½)), σ_w the angle form with
    m = round(2πR / P_w) wales (negative: β increases to the left of up, J = N×)."""
    k = round(height / pc - 0.5)
    z = mesh.vertices[:, 2]
    sigma_c = d0(mesh) @ (z * pc * (k + 0.5) / height)
    th = np.arctan2(mesh.vertices[:, 1], mesh.vertices[:, 0])
    i, j = mesh.edges.T
    dth = np.angle(np.exp(1j * (th[j] - th[i])))
    m = round(2 * np.pi * radius / pw)
    return sigma_c, -(m * pw / (2 * np.pi)) * dth, k + 1, m


@pytest.mark.parametrize("rings,around,height,pc,pw", [(28, 40, 3.0, 0.23, 0.2),
                                                       (20, 30, 2.0, 0.31, 0.27)])
def test_plain_cylinder_rows_times_columns(rings, around, height, pc, pw):
    mesh = cylinder(rings=rings, around=around, radius=1.0, height=height, jitter=0.3, seed=2)
    sc, sw, n_rows, n_cols = exact_forms(mesh, height, 1.0, pc, pw)
    res = trace_knitgraph(mesh, sc, sw, pc, pw, time=mesh.vertices[:, 2])
    g = res.graph
    assert g.n == n_rows * n_cols
    rows = g.rows()
    assert len(rows) == n_rows and all(len(r) == n_cols for r in rows)
    rep = check_knitgraph(g, res.row_ends)
    assert rep.ok and rep.closed_rows == n_rows
    ce, we = g.course_edges(), g.wale_edges()
    assert len(ce) == n_rows * n_cols and len(we) == (n_rows - 1) * n_cols
    p = g.positions
    # rows run counter-clockwise seen from the top; wales go up in time
    assert np.all(np.cross(p[ce[:, 0]], p[ce[:, 1]])[:, 2] > 0)
    assert np.all(p[we[:, 1], 2] > p[we[:, 0], 2])
    # wale edges ≈ the course spacing, course edges ≈ the chord of one wale
    lw = np.linalg.norm(p[we[:, 1]] - p[we[:, 0]], axis=1)
    assert abs(lw.mean() - height / (n_rows - 0.5)) < 0.02 * pc
    assert res.warnings == [] and res.increases == 0 and res.decreases == 0


def test_texture_integers_match_d1():
    mesh = cylinder(rings=10, around=12, jitter=0.3, seed=3)
    rng = np.random.default_rng(0)
    P = 0.4
    sigma = d0(mesh) @ rng.normal(size=mesh.n_vertices)
    sigma += P * rng.integers(-2, 3, size=mesh.n_edges)  # whole periods on edges: closed mod P
    tex = integrate(mesh, sigma, P, P / 4)
    assert np.array_equal(tex.face_k, np.rint(d1(mesh) @ sigma / P).astype(int))
    assert np.abs(tex.face_k).sum() > 0
    i, j = mesh.edges.T
    assert np.allclose(tex.value[i] + sigma - tex.value[j] - P * tex.shift, 0, atol=1e-9)
    assert np.all((tex.value >= 0) & (tex.value < P))
    frac = np.mod((tex.value - tex.level) / P, 1.0)
    assert np.min(np.minimum(frac, 1 - frac)) >= 1e-4  # no vertex on a level


def test_form_not_closed_mod_p_names_the_edge():
    mesh = cylinder(rings=6, around=8)
    sigma = np.zeros(mesh.n_edges)
    sigma[mesh.loops[0].edges] = 0.013  # the bottom loop integrates to 8·0.013, not a multiple
    with pytest.raises(TraceError, match="not closed modulo P on edge"):
        trace_knitgraph(mesh, sigma, sigma, 0.3, 0.3)


def test_bad_form_shapes_and_periods():
    mesh = cylinder(rings=6, around=8)
    ok = np.zeros(mesh.n_edges)
    with pytest.raises(TraceError, match="one value per edge"):
        trace_knitgraph(mesh, ok[:-1], ok, 0.3, 0.3)
    with pytest.raises(TraceError, match="period must be positive"):
        trace_knitgraph(mesh, ok, ok, 0.0, 0.3)
    bad = ok.copy()
    bad[3] = np.nan
    with pytest.raises(TraceError, match="non-finite values \\(edge 3\\)"):
        trace_knitgraph(mesh, ok, bad, 0.3, 0.3)


def test_surface_lengths_follow_the_polygon_and_never_undercut_chords():
    around, radius = 8, 1.0
    mesh = cylinder(rings=10, around=around, radius=radius, height=2.0)
    pc, pw = 0.3, 0.7
    sc, sw, n_rows, n_cols = exact_forms(mesh, 2.0, radius, pc, pw)
    res = trace_knitgraph(mesh, sc, sw, pc, pw, time=mesh.vertices[:, 2])
    g = res.graph
    lc, lw = res.surface_lengths()
    ce, we = g.course_edges(), g.wale_edges()
    chord_c = np.linalg.norm(g.positions[ce[:, 1]] - g.positions[ce[:, 0]], axis=1)
    chord_w = np.linalg.norm(g.positions[we[:, 1]] - g.positions[we[:, 0]], axis=1)
    assert (lc >= chord_c - 1e-12).all() and (lw >= chord_w - 1e-12).all()
    assert (lc > chord_c + 1e-3).any()  # rows bend over the prism's vertical edges
    # each closed row runs round the octagon: its course edges add up to the perimeter
    perimeter = around * 2 * radius * np.sin(np.pi / around)
    row_of = g.row_of()
    for r in range(n_rows):
        assert abs(lc[row_of[ce[:, 0]] == r].sum() - perimeter) < 1e-9
    # wales are straight on the prism's flat sides: along the surface = chord = row spacing,
    # rows lie H / (K + ½) apart (``exact_forms``, n_rows = K + 1)
    assert np.allclose(lw, chord_w) and np.allclose(lw, 2.0 / (n_rows - 0.5), rtol=1e-9)


def test_choose_level_on_dense_values_takes_the_widest_gap():
    from planner.trace.texture import LEVEL_MARGIN, MIN_CLEARANCE, choose_level

    rng = np.random.default_rng(3)
    value = rng.uniform(0.0, 1.0, 200_000)  # ~4000 values inside the ±1 % window
    level = choose_level(value, 1.0, 0.25)
    clearance = np.min(np.abs(np.mod(value - level + 0.5, 1.0) - 0.5))
    assert abs(level - 0.25) <= 0.01 + 1e-12
    assert MIN_CLEARANCE <= clearance < LEVEL_MARGIN  # dense: the margin is impossible here


def test_choose_level_keeps_the_margin_when_it_can():
    from planner.trace.texture import LEVEL_MARGIN, choose_level

    value = np.array([0.25, 0.2500001, 0.7])
    level = choose_level(value, 1.0, 0.25)
    assert np.min(np.abs(np.mod(value - level + 0.5, 1.0) - 0.5)) >= LEVEL_MARGIN - 1e-15
    assert abs(level - 0.25) < 2 * LEVEL_MARGIN
