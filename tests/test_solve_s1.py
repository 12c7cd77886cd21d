"""S1 solve: integrality, residuals, exactness against brute force, the paper's Fig. 6 case,
boundary-tight / wale-closure counts, Stokes on the solution, and a HiGHS QP cross-check."""

from __future__ import annotations

import itertools

import highspy
import numpy as np
import pytest
from material import MESHES

from planner import dec
from planner.constraints import (
    ConstraintConflictError,
    ConstraintError,
    ConstraintSet,
    FaceIndex,
    LevelSet,
    Polyline,
    StripeAlignment,
    StripePlacement,
    SurfacePoint,
    VertexPath,
    compile_system,
    point_on_edge,
)
from planner.mesh.generate import cylinder
from planner.solve import (
    ConstrainedLeastSquares,
    reduce_to_integers,
    solve_form,
    solve_relaxed,
    solve_s1,
)

AROUND = 10


def cylinder_forms(m, radius=1.0):
    """ω_c = d0(z) and ω_w = −R·Δθ per edge (J = N×∇h turns +z into −θ̂)."""
    x = m.vertices
    i, j = m.edges.T
    dth = (np.arctan2(x[j, 1], x[j, 0]) - np.arctan2(x[i, 1], x[i, 0]) + np.pi) % (2 * np.pi)
    return x[j, 2] - x[i, 2], -radius * (dth - np.pi)


def face_id(ring: int, a: int, second: bool = False) -> int:
    """Faces of ``cylinder``: band ``ring`` (between rings ring and ring+1), column a."""
    return 2 * (ring * AROUND + a) + int(second)


def ring_integral(m, sigma, ring):
    """∮σ along vertex ring ``ring``, counter-clockwise seen from +z."""
    vs = [ring * AROUND + a for a in range(AROUND)] + [ring * AROUND]
    total = 0.0
    for a, b in zip(vs[:-1], vs[1:], strict=True):
        e, s = m.edge_id(a, b)
        total += s * sigma[e]
    return total


def check_solution(m, system, sol):
    P = system.period
    assert sol.integrality_error <= 1e-9 * P
    D = dec.d1(m) @ sol.sigma
    np.testing.assert_allclose(D, P * sol.k_faces, atol=1e-9 * P, rtol=0)
    k = np.array([sol.integers[lab] for lab in system.integer_labels])
    assert np.abs(system.residual(sol.sigma, k)).max(initial=0.0) <= 1e-9 * P
    assert sol.max_residual <= 1e-9 * P
    assert sol.lower_bound <= sol.objective * (1 + 1e-9) + 1e-12
    # Theorem 3.1 with the corrected sign: Σ P k = Σ ∮ (induced orientation)
    assert P * sol.k_faces.sum() == pytest.approx(sum(lp.integral(sol.sigma) for lp in m.loops),
                                                  abs=1e-9 * P)


def test_plain_cylinder_counts_boundary_tight_and_wale_closure():
    H, R = 6.0, 1.0
    m = cylinder(27, AROUND, radius=R, height=H)
    wc, ww = cylinder_forms(m, R)
    for Pc, Pw in ((0.46, 0.4), (0.37, 0.55)):
        s = solve_s1(m, wc, ww, ConstraintSet(), Pc, Pw)
        (k_bs,) = s.course.integers.values()
        assert k_bs == round(H / Pc - 0.5)  # rows at P/4 + jP, j = 0..k_bs: k_bs + 1 course rows
        top = m.loops[1] if m.vertices[m.loops[1].vertices[0], 2] > 1 else m.loops[0]
        path_integral = [v for lab, v in s.course.integers.items() if "loop 0→1" in lab]
        assert path_integral == [k_bs]
        assert top.integral(s.course.sigma) == pytest.approx(0.0, abs=1e-12)
        (m_w,) = s.wale.integers.values()
        relaxed = solve_relaxed(s.wale_system, ww, dec.energy_weights(m))
        assert m_w == round(float(relaxed.k[0]))
        assert abs(m_w) == round(2 * np.pi * R / Pw)
        assert m.loops[0].integral(s.wale.sigma) == pytest.approx(Pw * m_w, abs=1e-9)
        for sol, system in ((s.course, s.course_system), (s.wale, s.wale_system)):
            check_solution(m, system, sol)
            assert sol.proven_optimal


def test_relaxation_is_the_lower_bound():
    m = cylinder(14, AROUND, jitter=0.3, seed=2)
    wc, _ = cylinder_forms(m)
    system = compile_system(m, ConstraintSet(), "course", 0.5)
    w = dec.energy_weights(m)
    sol = solve_form(m, wc, w, system, 0.5)
    assert solve_relaxed(system, wc, w).objective == pytest.approx(sol.lower_bound, rel=1e-9,
                                                                   abs=1e-14)


def _pair(r1=8, r2=12, a=3):
    return (FaceIndex(face_id(r1, a), 1, "course", "plus"),
            FaceIndex(face_id(r2, a, True), -1, "course", "minus"))


def test_brute_force_matches_exact_search():
    m = cylinder(18, AROUND, height=4.0, jitter=0.35, seed=5)
    wc, _ = cylinder_forms(m)
    w = dec.energy_weights(m)
    P = 0.53
    entries = (*_pair(5, 9),
               StripePlacement(SurfacePoint(face_id(4, 7), (0.2, 0.5, 0.3)), name="p1"),
               StripePlacement(SurfacePoint(face_id(9, 3), (0.3, 0.3, 0.4)), name="p-singular"),
               StripePlacement(SurfacePoint(face_id(12, 1, True), (0.6, 0.1, 0.3)), name="p3"))
    system = compile_system(m, ConstraintSet(entries), "course", P)
    assert system.n_integers == 4  # three placements + one boundary-tight path
    sol = solve_form(m, wc, w, system, P)
    check_solution(m, system, sol)
    assert sol.proven_optimal
    factor = ConstrainedLeastSquares(system.A, w)
    k_star = np.array([sol.integers[lab] for lab in system.integer_labels])
    best = (np.inf, None)
    for dk in itertools.product(range(-2, 3), repeat=system.n_integers):
        k = k_star + np.array(dk)
        sigma, res = factor.solve(wc, system.b - system.C @ k, 1e-13)
        assert np.abs(res).max() < 1e-9
        J = float((sigma - wc) @ (w * (sigma - wc)))
        best = min(best, (J, tuple(k)), key=lambda t: t[0])
    assert best[0] == pytest.approx(sol.objective, rel=1e-10)
    assert best[1] == tuple(k_star)
    # the reduced quadratic is the energy itself
    red = reduce_to_integers(system, wc, w, factor)
    assert red.objective(k_star) == pytest.approx(sol.objective, rel=1e-9)


def test_fig6_level_set_joins_a_singular_pair():
    m = cylinder(27, AROUND)
    wc, _ = cylinder_forms(m)
    w = dec.energy_weights(m)
    P = 0.46
    pair = _pair(8, 12, 3)
    # γ: vertical edge path from a corner of the +1 face up to a corner of the −1 face
    gamma = VertexPath((9 * AROUND + 4, 12 * AROUND + 4))
    free = solve_form(m, wc, w, compile_system(m, ConstraintSet(pair), "course", P), P)
    system = compile_system(m, ConstraintSet((*pair, LevelSet(gamma, 0.0, name="join"))),
                            "course", P)
    joined = solve_form(m, wc, w, system, P)
    check_solution(m, system, joined)
    row = system.row_labels.index("join: ∫γσ = 0")
    assert abs((system.A @ free.sigma)[row]) > P  # the pair 3 rings apart: about 2P
    assert abs((system.A @ joined.sigma)[row]) <= 1e-9 * P
    assert joined.objective > free.objective
    for sol in (free, joined):
        assert sol.k_faces[face_id(8, 3)] == 1 and sol.k_faces[face_id(12, 3, True)] == -1
        assert np.count_nonzero(sol.k_faces) == 2
        # Lemma 1 / Stokes: rings below and above the pair carry 0, rings between −(+1)
        for ring, expected in ((3, 0), (8, 0), (9, -1), (11, -1), (12, -1), (13, 0), (20, 0)):
            assert ring_integral(m, sol.sigma, ring) / P == pytest.approx(expected, abs=1e-9)


def _crossings(m, start_uv, end_uv):
    """Edge crossings of the straight segment start→end in the (column, ring) chart."""
    uv = np.column_stack([np.tile(np.arange(AROUND), len(m.vertices) // AROUND),
                          np.repeat(np.arange(len(m.vertices) // AROUND), AROUND)]).astype(float)
    p, q = np.asarray(start_uv), np.asarray(end_uv)
    hits = []
    for i, j in m.edges:
        a, b = uv[i], uv[j]
        if abs(a[0] - b[0]) > 1:
            continue  # the seam
        M = np.column_stack([q - p, a - b])
        if abs(np.linalg.det(M)) < 1e-12:
            continue
        s, t = np.linalg.solve(M, a - p)
        if 0 < s < 1 and 0 <= t <= 1:
            hits.append((s, int(i), int(j), float(t)))
    return [point_on_edge(m, i, j, t) for _, i, j, t in sorted(hits)]


def test_fig6_stripe_alignment_joins_a_singular_pair():
    m = cylinder(27, AROUND)
    wc, _ = cylinder_forms(m)
    w = dec.energy_weights(m)
    P = 0.46
    pair = _pair(8, 12, 3)
    # centroid of the +1 face (column 3+2/3, ring 8+1/3) to that of the −1 face (3+1/3, 12+2/3)
    pts = _crossings(m, (3 + 2 / 3, 8 + 1 / 3), (3 + 1 / 3, 12 + 2 / 3))
    assert len(pts) > 6
    brush = StripeAlignment(Polyline(tuple(pts)), name="brush")
    system = compile_system(m, ConstraintSet((*pair, brush)), "course", P)
    sol = solve_form(m, wc, w, system, P)
    check_solution(m, system, sol)
    rows = [r for r, lab in enumerate(system.row_labels) if lab.startswith("brush")]
    assert len(rows) == len(pts) - 1
    free = solve_form(m, wc, w, compile_system(m, ConstraintSet(pair), "course", P), P)
    assert np.abs(system.A[rows] @ free.sigma).sum() > P  # unconstrained: not a level set
    assert np.abs(system.A[rows] @ sol.sigma).max() <= 1e-9 * P
    for ring, expected in ((5, 0), (10, -1), (16, 0)):
        assert ring_integral(m, sol.sigma, ring) / P == pytest.approx(expected, abs=1e-9)


def test_wale_singular_pair_and_stokes():
    m = cylinder(20, AROUND, jitter=0.3, seed=4)
    wc, ww = cylinder_forms(m)
    entries = (FaceIndex(face_id(4, 2), 1, "wale", "inc"),
               FaceIndex(face_id(14, 6), -1, "wale", "dec"),
               FaceIndex(face_id(6, 1), 1, "course"), FaceIndex(face_id(6, 6), -1, "course"))
    s = solve_s1(m, wc, ww, ConstraintSet(entries), 0.5, 0.45)
    check_solution(m, s.course_system, s.course)
    check_solution(m, s.wale_system, s.wale)
    assert s.wale.k_faces[face_id(4, 2)] == 1 and s.wale.k_faces[face_id(14, 6)] == -1
    (m_w,) = s.wale.integers.values()
    # the +1 face sits between the bottom loop and the ring it changes: top = bottom + P
    top_ccw = ring_integral(m, s.wale.sigma, 19)
    bottom_ccw = ring_integral(m, s.wale.sigma, 0)
    assert bottom_ccw - top_ccw == pytest.approx(0.0, abs=1e-9)  # +1 and −1 cancel
    assert ring_integral(m, s.wale.sigma, 10) - bottom_ccw == pytest.approx(-0.45, abs=1e-9)
    assert isinstance(m_w, int)


def _highs_qp(A, rhs, w, omega):
    """min Σ w(σ−ω)² s.t. Aσ = rhs with HiGHS (½ xᵀQx + cᵀx, Q = 2W, c = −2Wω)."""
    import scipy.sparse as sp

    n = A.shape[1]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, A.shape[0]
    lp.col_cost_ = -2 * w * omega
    lp.col_lower_ = np.full(n, -highspy.kHighsInf)
    lp.col_upper_ = np.full(n, highspy.kHighsInf)
    lp.row_lower_ = lp.row_upper_ = np.asarray(rhs, dtype=float)
    Acsc = sp.csc_matrix(A)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_ = Acsc.indptr, Acsc.indices
    lp.a_matrix_.value_ = Acsc.data
    h.passModel(lp)
    hess = highspy.HighsHessian()
    hess.dim_, hess.format_ = n, highspy.HessianFormat.kTriangular
    hess.start_, hess.index_, hess.value_ = np.arange(n + 1), np.arange(n), 2 * w
    h.passHessian(hess)
    h.run()
    assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal
    return np.array(h.getSolution().col_value)


def test_continuous_part_matches_highs_qp():
    m = cylinder(10, AROUND, height=3.0, jitter=0.3, seed=7)
    wc, _ = cylinder_forms(m)
    w = dec.energy_weights(m)
    P = 0.4
    entries = (FaceIndex(face_id(3, 2), 1), FaceIndex(face_id(6, 7, True), -1),
               LevelSet(VertexPath((4 * AROUND + 3, 6 * AROUND + 7)), name="ls"),
               StripePlacement(SurfacePoint(face_id(5, 5), (0.3, 0.3, 0.4)), name="p"))
    system = compile_system(m, ConstraintSet(entries), "course", P)
    sol = solve_form(m, wc, w, system, P)
    k = np.array([sol.integers[lab] for lab in system.integer_labels])
    ref = _highs_qp(system.A, system.b - system.C @ k, w, wc)
    np.testing.assert_allclose(sol.sigma, ref, atol=1e-6)
    J_ref = float((ref - wc) @ (w * (ref - wc)))
    assert sol.objective == pytest.approx(J_ref, rel=1e-6)
    assert sol.objective <= J_ref + 1e-9


def test_contradicting_level_sets_are_reported_by_name():
    m = cylinder(10, AROUND)
    wc, _ = cylinder_forms(m)
    path = VertexPath((2 * AROUND + 1, 6 * AROUND + 1))
    entries = (LevelSet(path, 0.0, name="level_set[0] 'a'"),
               LevelSet(path, 0.3, name="level_set[1] 'b'"))
    system = compile_system(m, ConstraintSet(entries), "course", 0.5)
    with pytest.raises(ConstraintConflictError) as err:
        solve_form(m, wc, dec.energy_weights(m), system, 0.5)
    assert "level_set[0] 'a'" in err.value.labels and "level_set[1] 'b'" in err.value.labels
    assert "contradict" in str(err.value)


def test_level_set_along_an_aligned_boundary_contradicts_alignment():
    m = cylinder(10, AROUND)
    wc, _ = cylinder_forms(m)
    along = VertexPath((0, 1, 2, 3))
    system = compile_system(m, ConstraintSet((LevelSet(along, 0.2, name="ls-on-rim"),)),
                            "course", 0.5)
    with pytest.raises(ConstraintConflictError) as err:
        solve_form(m, wc, dec.energy_weights(m), system, 0.5)
    assert "ls-on-rim" in err.value.labels and "boundary_alignment" in err.value.labels
    # the same path with value 0 is redundant, not contradictory
    ok = compile_system(m, ConstraintSet((LevelSet(along, 0.0, name="ls-on-rim"),)), "course",
                        0.5)
    assert solve_form(m, wc, dec.energy_weights(m), ok, 0.5).max_residual <= 1e-9 * 0.5


def test_helix_cycle_around_a_lone_singularity_contradicts_fixed_indices():
    from planner.constraints import HelixElimination

    m = cylinder(12, AROUND)
    wc, _ = cylinder_forms(m)
    ring = tuple(6 * AROUND + a for a in range(AROUND))
    entries = (FaceIndex(face_id(3, 2), 1, name="a"), FaceIndex(face_id(8, 2), -1, name="b"),
               HelixElimination(VertexPath(ring), name="cycle"))
    system = compile_system(m, ConstraintSet(entries), "course", 0.5)
    with pytest.raises(ConstraintConflictError) as err:
        solve_form(m, wc, dec.energy_weights(m), system, 0.5)
    assert "cycle" in err.value.labels


def test_free_face_index_tied_by_stokes_is_solved_and_flagged():
    m = cylinder(12, AROUND)
    wc, _ = cylinder_forms(m)
    system = compile_system(m, ConstraintSet((FaceIndex(30, 1), FaceIndex(70, None))),
                            "course", 0.5)
    sol = solve_form(m, wc, dec.energy_weights(m), system, 0.5)
    assert sol.integers["face 70 index"] == -1  # Σ k = 0 with σ_c|∂M = 0
    check_solution(m, system, sol)
    assert not sol.proven_optimal  # the exact-penalty path is not claimed optimal


def test_relaxed_solve_reuses_one_factorisation():
    from planner.solve import relaxed_factor

    m = cylinder(12, AROUND, jitter=0.3, seed=1)
    wc, ww = cylinder_forms(m)
    w = dec.energy_weights(m)
    entries = tuple(FaceIndex(f, None, "wale") for f in range(m.n_faces))
    system = compile_system(m, ConstraintSet(entries), "wale", 0.4)
    assert system.n_integers == m.n_faces + 1
    factor = relaxed_factor(system, w)
    rng = np.random.default_rng(0)
    for omega in (ww, ww + 0.05 * rng.normal(size=m.n_edges)):
        a = solve_relaxed(system, omega, w, factor)
        b = solve_relaxed(system, omega, w)
        np.testing.assert_allclose(a.sigma, b.sigma, atol=1e-12)
        # with every face free only the closure row is dropped too: σ = ω exactly
        np.testing.assert_allclose(a.sigma, omega, atol=1e-12)
        faces = system.integer_faces >= 0
        np.testing.assert_allclose(a.k[faces] * 0.4, dec.d1(m) @ omega, atol=1e-12)
    # fix every face index to 0 but keep the closure integer: S1 on the remaining one
    cols = {j: 0 for j in np.nonzero(system.integer_faces >= 0)[0]}
    fixed = system.fix_integers(cols)
    assert fixed.n_integers == 1
    sol = solve_form(m, ww, w, fixed, 0.4)
    check_solution(m, fixed, sol)
    assert len(sol.integers) == m.n_faces + 1


def test_shared_cylinder_with_the_pipeline_guidance_forms():
    from planner.guidance import guidance_forms
    from planner.mesh.load import load_mesh
    from planner.timefunction import harmonic_time

    m = load_mesh(MESHES / "cylinder-27x10.obj")
    z = m.vertices[:, 2]
    bottom = min(m.loops, key=lambda lp: z[lp.vertices].mean())
    top = max(m.loops, key=lambda lp: z[lp.vertices].mean())
    wc, ww = guidance_forms(m, harmonic_time(m, [bottom.id], [top.id]))
    H = float(np.ptp(z))
    Pc, Pw = 0.41, 0.3
    s = solve_s1(m, wc, ww, ConstraintSet(root_loop=bottom.id), Pc, Pw)
    check_solution(m, s.course_system, s.course)
    check_solution(m, s.wale_system, s.wale)
    assert list(s.course.integers.values()) == [round(H / Pc - 0.5)]
    (m_w,) = s.wale.integers.values()
    assert abs(m_w) == round(top.length / Pw)  # ∮ω_w = ± loop length (chords)
    assert s.course.proven_optimal and s.wale.proven_optimal


def test_placement_from_the_far_loop_puts_the_stripe_centre_on_the_point():
    m = cylinder(14, AROUND, height=3.0, jitter=0.3, seed=8)
    wc, _ = cylinder_forms(m)
    w = dec.energy_weights(m)
    P = 0.37
    q = SurfacePoint(face_id(9, 4), (0.5, 0.2, 0.3))
    far = StripePlacement(q, from_loop=1, name="far")
    system = compile_system(m, ConstraintSet((far,)), "course", P)
    sol = solve_form(m, wc, w, system, P)
    check_solution(m, system, sol)
    # measure α(q) from the root loop with a separate row
    probe = compile_system(m, ConstraintSet((StripePlacement(q, name="probe"),)), "course", P)
    row = probe.integer_rows[probe.integer_labels.index("probe")]
    alpha = float((probe.A @ sol.sigma)[row])
    assert (alpha - P / 4 + P / 2) % P - P / 2 == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ConstraintError, match="needs boundary_tight = true"):
        compile_system(m, ConstraintSet((far,), boundary_tight=False), "course", P)
