"""S2's one factorisation per form (``planner.s2.green``): its cached columns solve
``(AW⁻¹Aᵀ + εI) g = e`` and give σ's change per move (checked against refined solves), each
asked once; the
symmetric factorisation solves the same problem as the default one; the form's own S1 search
for the non-face integers finds S1's integers."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.form import S2Form, with_free_faces
from planner.solve import ConstrainedLeastSquares, solve_form
from planner.timefunction import harmonic_time

P = 0.4


@pytest.fixture(scope="module")
def tube():
    mesh = cylinder(rings=6, around=10, radius=1, height=2, jitter=0.2, seed=5)
    h = harmonic_time(mesh, [0], [1])
    oc, ow = guidance_forms(mesh, h)
    return mesh, oc, ow


def _form(mesh, omega, which="course"):
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    return S2Form(mesh, compile_system(mesh, cset, which, P), omega, energy_weights(mesh))


def test_cached_columns_solve_s_and_give_sigmas_change_asked_once_each(tube):
    mesh, oc, _ = tube
    form = _form(mesh, oc)
    green = form.green
    A = form.sys.A.toarray()
    S = A @ np.diag(1.0 / form.w) @ A.T + green.factor.eps * np.eye(A.shape[0])
    scale = np.abs(S).max()
    faces = [3, 40, 77]
    for f in faces:
        r = green.row_of_face[f]
        g = green.column(f)
        e = np.zeros(len(S))
        e[r] = 1.0
        # (S + εI) g_f = e_row(f); S is near-singular (redundant rows), so the identity is
        # checked as a residual relative to |S||g|, not entrywise against a dense inverse
        assert np.abs(S @ g - e).max() <= 1e-8 * scale * np.abs(g).max()
        assert green.diag(f) == g[r]
    assert green.solves == len(faces)
    green.load_z(faces)  # z_f = W⁻¹Aᵀ g_f from the kept columns: no new back-solve
    assert green.solves == len(faces)
    # a dipole a → b changes σ by P (z_b − z_a): the oracle is two refined solves
    a, b = faces[0], faces[1]
    k0 = np.zeros(form.sys.n_integers, dtype=np.int64)
    kf = np.zeros(mesh.n_faces, dtype=np.int64)
    kf[a], kf[b] = -1, 1
    s0, _, _ = form.solve(k0)
    s1, _, _ = form.solve(form.with_faces(k0, kf))
    za, zb = green.Z[:, green.z_columns([a, b])].T
    assert np.allclose(s1 - s0, P * (zb - za), atol=1e-6 * P)  # unrefined LU vs refined
    green.forget(set())
    assert green.diag(faces[0]) > 0 and green.solves == len(faces)  # diagonals outlive forget
    green.column(faces[0])
    assert green.solves == len(faces) + 1  # the column itself was dropped
    # the potential: (S + εI) λ = A(σ − ω)
    sigma = oc + np.random.default_rng(1).normal(0, 0.05, mesh.n_edges)
    lam = green.potential(sigma, form.omega)
    rhs = A @ (sigma - form.omega)
    assert np.abs(S @ lam - rhs).max() <= 1e-8 * scale * np.abs(lam).max()


def test_symmetric_mode_solves_the_same_constrained_problem(tube):
    mesh, oc, _ = tube
    form = _form(mesh, oc)
    A, w = form.sys.A, form.w
    kf = np.zeros(mesh.n_faces, dtype=np.int64)
    kf[[5, 50]] = (1, -1)  # a dipole: consistent rows, so the residual must vanish
    k = form.with_faces(np.zeros(form.sys.n_integers, dtype=np.int64), kf)
    rhs = form.sys.b - form.sys.C @ k.astype(float)
    default = ConstrainedLeastSquares(A, w)
    sym = ConstrainedLeastSquares(A, w, symmetric=True)
    s0, r0 = default.solve(oc, rhs, 1e-12 * P)
    s1, r1 = sym.solve(oc, rhs, 1e-12 * P)
    assert np.abs(r0).max() <= 1e-9 * P and np.abs(r1).max() <= 1e-9 * P
    assert np.allclose(s0, s1, atol=1e-9 * P)
    assert sym.lu.L.nnz + sym.lu.U.nnz < default.lu.L.nnz + default.lu.U.nnz  # less fill


@pytest.mark.parametrize("which", ["course", "wale"])
def test_the_non_face_integers_are_s1s_on_the_forms_own_factorisation(tube, which):
    mesh, oc, ow = tube
    form = _form(mesh, oc if which == "course" else ow, which)
    has_rest = form.sys.integer_faces < 0
    assert has_rest.any()  # boundary-tight paths (course), wale closure (wale)
    rng = np.random.default_rng(3)
    for _ in range(3):
        kf = np.zeros(mesh.n_faces, dtype=np.int64)
        kf[rng.choice(mesh.n_faces, 2, replace=False)] = (1, -1)
        k = form.with_faces(np.zeros(form.sys.n_integers, dtype=np.int64), kf)
        got = form.optimise_rest(mesh, k)
        faces = np.nonzero(~has_rest)[0]
        fixed = form.sys.fix_integers({int(c): int(k[c]) for c in faces})
        sol = solve_form(mesh, form.omega, form.w, fixed, P)  # the oracle: S1 itself
        want = [sol.integers[lab] for c, lab in enumerate(form.sys.integer_labels)
                if has_rest[c]]
        assert got[has_rest].tolist() == want
        assert np.array_equal(got[~has_rest], k[~has_rest])


def test_z_rows_across_storage_blocks_are_each_faces_own_column():
    """Loading z columns in batches that straddle the storage blocks (``Z_BLOCK`` rows) keeps
    every face's column exactly ``W⁻¹Aᵀ g_f`` of its own back-solve (bit for bit, as one face at
    a time), and ``z_rows`` reads them back in any order."""
    from planner.s2.green import Z_BLOCK

    mesh = cylinder(rings=12, around=14, radius=1, height=2, jitter=0.2, seed=5)
    form = _form(mesh, guidance_forms(mesh, harmonic_time(mesh, [0], [1]))[0])
    green, fac = form.green, form.green.factor
    rng = np.random.default_rng(4)
    faces = rng.permutation(np.nonzero(green.row_of_face >= 0)[0])[:Z_BLOCK + 40]
    assert len(faces) > Z_BLOCK
    green.load_z(faces[:Z_BLOCK - 10])
    green.load_z(faces)  # the second batch crosses into a second block
    assert green.solves == len(faces) and green.Z.shape == (mesh.n_edges, len(faces))
    order = rng.permutation(faces)
    rows = green.z_rows(green.z_columns(order))
    for f, z in zip(order, rows, strict=True):
        e = np.zeros(green.n_rows)
        e[green.row_of_face[f]] = 1.0
        own = (fac.AT @ fac.lu.solve(e)[:, None])[:, 0] * fac.winv
        assert np.array_equal(z, own)
    assert np.array_equal(green.Z[:, green.z_columns(order)].T, rows)
    with pytest.raises(KeyError, match="load_z"):
        unloaded = next(f for f in range(mesh.n_faces) if f not in green.zcol
                        and green.row_of_face[f] >= 0)
        green.z_columns([unloaded])
