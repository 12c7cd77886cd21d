"""S2's move scoring: exact energies from cached columns, the λ identity, cluster cancels."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.form import S2Form, with_free_faces
from planner.s2.mover import Move, Mover
from planner.s2.moves import cancel_cluster
from planner.timefunction import harmonic_time

P = 0.23


@pytest.fixture(scope="module")
def course():
    mesh = cylinder(rings=20, around=28, radius=1, height=3, jitter=0.3, seed=2)
    h = harmonic_time(mesh, [0], [1])
    oc, _ = guidance_forms(mesh, h)
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    form = S2Form(mesh, compile_system(mesh, cset, "course", P), oc, energy_weights(mesh))
    return mesh, form


def _state(mesh, form, charges):
    k = np.zeros(form.sys.n_integers, dtype=np.int64)
    for f, s in charges.items():
        k[form.col_of_face[f]] = s
    k = form.optimise_rest(mesh, k)
    sigma, energy, _ = form.solve(k)
    return Mover(form, k, sigma, energy)


def _faces_at(mesh, z, angle):
    c = mesh.vertices[mesh.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])
    return int(np.argmin((c[:, 2] - z) ** 2 + np.angle(np.exp(1j * (ang - angle))) ** 2))


def test_scored_energy_is_the_exact_solve_and_lambda_is_the_gradient_term(course):
    mesh, form = course
    a, b = _faces_at(mesh, 1.0, 0.0), _faces_at(mesh, 1.6, 2.0)
    c, d = _faces_at(mesh, 2.0, 1.0), _faces_at(mesh, 2.0, 1.5)
    mover = _state(mesh, form, {})
    moves = [Move("add a pair", {a: 1, b: -1}), Move("add a pair elsewhere", {c: 1, d: -1})]
    pick = mover.best(moves, [])
    e_each = [mover.best([m], []).energy for m in moves]
    assert pick.energy == pytest.approx(min(e_each))  # scored together = scored one by one
    mover.apply(pick.change, pick.energy)
    sigma, energy, _ = form.solve(mover.k)
    assert mover.energy == pytest.approx(energy, rel=1e-5)  # unrefined LU vs refined solve
    assert np.allclose(mover.sigma, sigma, atol=1e-6)
    # W(σ−ω)·z_f = λ_f with λ = S⁻¹A(σ−ω): the linear term needs no product with Z
    direct = (form.w * (mover.sigma - form.omega)) @ mover.Z
    assert np.allclose(mover.linear_terms, direct, atol=1e-9 * max(1.0, np.abs(direct).max()))
    # a second mover of the same form reuses the cached columns (no new back-solves)
    m = form.green.solves
    other = Mover(form, mover.k, mover.sigma, mover.energy)
    other.best(moves, [])
    assert form.green.solves == m > 0


def test_a_stalled_helix_cancels_the_pairs_near_its_ends_only(course):
    mesh, form = course
    near = {_faces_at(mesh, 1.5, 0.0): 1, _faces_at(mesh, 1.5, 0.4): -1,
            _faces_at(mesh, 1.6, -0.3): -1, _faces_at(mesh, 1.4, 0.2): 1}
    far = {_faces_at(mesh, 1.5, np.pi): 1, _faces_at(mesh, 1.5, np.pi - 0.4): -1}
    assert len(set(near) | set(far)) == 6
    mover = _state(mesh, form, {**near, **far})
    ends = (next(iter(near)), list(near)[1])
    notes = cancel_cluster(mover, ends, mesh.vertices[mesh.faces].mean(axis=1), 3 * P)
    kf = form.faces(mover.k)
    assert len(notes) == 2 and all("cancel the pair" in n for n in notes)
    assert not kf[list(near)].any()
    assert [int(kf[f]) for f in far] == list(far.values())
    sigma, energy, _ = form.solve(mover.k)
    assert mover.energy == pytest.approx(energy, rel=1e-5)  # unrefined LU vs refined solve
