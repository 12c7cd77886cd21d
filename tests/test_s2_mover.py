"""S2's move scoring: exact energies from cached columns, the λ identity, cluster cancels; the
pick against a brute force over refined solves, scores independent of batching, columns solved
only for the moves the energy orders."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.cycles import helix_cycle
from planner.s2.form import S2Form, with_free_faces
from planner.s2.mover import SCORE_ROWS, Move, Mover
from planner.s2.moves import cancel_cluster, unbalanced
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


def _mixed_moves(mesh, rng, n, kf=None):
    """n random moves of 1 to 3 faces, some of them called cancellations; with the face
    indices ``kf``, each keeps the total index (a lone face keeps its value), so that the
    rows stay consistent and a refined solve is an oracle for its energy."""
    moves = []
    for i in range(n):
        faces = [int(f) for f in rng.choice(mesh.n_faces, int(rng.integers(1, 4)),
                                            replace=False)]
        if kf is None:
            change = {f: int(rng.choice([-2, -1, 1, 2])) for f in faces}
        else:
            dv = [int(rng.choice([-2, -1, 1, 2])) for _ in faces[:-1]]
            dv.append(-sum(dv))
            change = {f: int(kf[f]) + d for f, d in zip(faces, dv, strict=True)}
        moves.append(Move(("cancel " if i % 5 == 0 else "move ") + str(i), change))
    return moves


def test_best_is_the_brute_force_pick_over_refined_solves(course):
    """The oracle: every move applied and re-solved exactly (refined solve), its cycles counted
    from the integers, then sorted by (unbalanced, cancellation first, energy)."""
    mesh, form = course
    h = harmonic_time(mesh, [0], [1])
    a, b = _faces_at(mesh, 1.0, 0.0), _faces_at(mesh, 2.0, 0.5)
    mover = _state(mesh, form, {a: 1, b: -1})
    cycles = [helix_cycle(mesh, h, a, b), helix_cycle(mesh, h, _faces_at(mesh, 0.5, 2.0),
                                                      _faces_at(mesh, 2.5, 2.5))]
    assert any(c.region.any() for c in cycles)
    rng = np.random.default_rng(7)
    kf = form.faces(mover.k)
    for prefer_cancel, force in ((False, False), (True, False), (True, True)):
        moves = _mixed_moves(mesh, rng, 30, kf)
        oracle = []
        for i, m in enumerate(moves):
            after = kf.copy()
            for f, v in m.change.items():
                after[f] = v
            _, e, _ = form.solve(form.with_faces(mover.k, after))
            first = 0 if prefer_cancel and m.is_cancellation else 1
            u = unbalanced(after, cycles)
            oracle.append(((first, u) if force else (u, first)) + (e, i))
        want = min(oracle)
        pick = mover.best(moves, cycles, prefer_cancel, force)
        assert pick.move is moves[want[3]]
        assert pick.unbalanced == (want[1] if force else want[0])
        assert pick.energy == pytest.approx(want[2], rel=1e-5)  # unrefined LU vs refined
        assert mover.unbalanced(moves, cycles).tolist() == [
            (o[1] if force else o[0]) for o in oracle]


def test_scores_do_not_depend_on_the_moves_scored_with_them(course):
    """Scoring many moves in one call (more than one block of ``SCORE_ROWS``) gives, bit for
    bit, the energy each gets alone, so batching cannot change a pick or a tie."""
    mesh, form = course
    mover = _state(mesh, form, {_faces_at(mesh, 1.2, 0.3): 1, _faces_at(mesh, 1.9, 1.0): -1})
    moves = _mixed_moves(mesh, np.random.default_rng(11), 2 * SCORE_ROWS + 3)
    together = mover.energies(moves)
    alone = [mover.energies([m])[0] for m in moves]
    assert together.tolist() == alone
    assert mover.energies(moves[::-1]).tolist() == alone[::-1]


def test_best_solves_columns_only_for_the_moves_the_energy_orders(course):
    """A move that leaves more cycles unbalanced than another cannot win whatever its energy:
    its faces get no z column (no back-solve)."""
    mesh, form = course
    h = harmonic_time(mesh, [0], [1])
    a, b = _faces_at(mesh, 0.8, 1.0), _faces_at(mesh, 2.2, 1.3)
    mover = _state(mesh, form, {a: 1, b: -1})
    cyc = helix_cycle(mesh, h, a, b)
    assert cyc.separates
    inside = [f for f in np.nonzero(cyc.region)[0] if f not in (a, b)
              and f not in form.green.zcol]
    outside = [f for f in np.nonzero(~cyc.region)[0] if f not in (a, b)
               and f not in form.green.zcol]
    lo = a if cyc.region[a] else b  # the end inside R: Σ_R k = k_lo ≠ 0, unbalanced
    s = int(form.faces(mover.k)[lo])
    # moving that end out of R balances the cycle; moving it within R leaves it unbalanced
    win = [Move("move out", {lo: 0, int(f): s}) for f in outside[:3]]
    lose = [Move("move within", {lo: 0, int(f): s}) for f in inside[:3]]
    pick = mover.best(lose + win, [cyc])
    assert pick.move in win and pick.unbalanced == 0
    assert all(int(f) in form.green.zcol for m in win for f in m.change)
    assert not any(int(f) in form.green.zcol for f in inside[:3])
