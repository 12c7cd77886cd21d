"""Refinement of stripe indices: exact move scores, downhill only, immovable faces kept, reach."""

from __future__ import annotations

import numpy as np
import pytest
from material import MESHES

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.form import S2Form, with_free_faces
from planner.s2.mover import Mover
from planner.s2.refine import energy_change, face_neighbours, refine_indices, spread_indices
from planner.timefunction import harmonic_time

PW = 0.2


def _wale_mover(mesh, start: dict[int, int]):
    h = harmonic_time(mesh, [0], [1])
    _, ow = guidance_forms(mesh, h)
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    form = S2Form(mesh, compile_system(mesh, cset, "wale", PW), ow, energy_weights(mesh))
    k = np.zeros(form.sys.n_integers, dtype=np.int64)
    for f, v in start.items():
        k[form.col_of_face[f]] = v
    k = form.optimise_rest(mesh, k)
    sigma, e, _ = form.solve(k)
    return form, Mover(form, k, sigma, e)


@pytest.fixture(scope="module")
def tube():
    return cylinder(rings=16, around=24, radius=1, height=2, jitter=0.2, seed=3)


def _ring_distance(nb, a: int) -> np.ndarray:
    """Face rings (edge adjacency) from face a to every face."""
    dist = np.full(nb.shape[0], -1)
    dist[a] = 0
    frontier, d = [a], 0
    while frontier:
        d += 1
        nxt = {int(g) for f in frontier for g in nb.indices[nb.indptr[f]:nb.indptr[f + 1]]
               if dist[g] < 0}
        for g in nxt:
            dist[g] = d
        frontier = list(nxt)
    return dist


def test_face_neighbours_share_an_edge_or_a_vertex():
    mesh = cylinder(rings=6, around=8, radius=1, height=1)
    nb = face_neighbours(mesh).toarray()
    assert np.array_equal(nb, nb.T) and nb.diagonal().all()
    f = 20
    shared = [len(set(mesh.faces[f]) & set(mesh.faces[g])) for g in np.nonzero(nb[f])[0]]
    assert sorted(shared) == [2, 2, 2, 3]  # three edge neighbours and the face itself
    nv = face_neighbours(mesh, by_vertex=True).toarray()
    assert (nv >= nb).all() and nv[f].sum() > nb[f].sum()


def test_scored_energy_changes_are_exact(tube):
    c = tube.vertices[tube.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])
    a = int(np.argmin((c[:, 2] - 0.8) ** 2 + ang ** 2))
    b = int(np.argmin((c[:, 2] - 0.9) ** 2 + (ang - 0.4) ** 2))  # a close ±1 dipole
    nb = face_neighbours(tube)
    far = int(np.nonzero(_ring_distance(nb, a) == 3)[0][0])
    # (from, to, amount): a move three rings on, a cancellation, a creation, a removal; and the
    # same with an index of size 2, which moves as a whole or sheds one unit
    for size in (1, 2):
        form, mover = _wale_mover(tube, {a: size, b: -size})
        green = form.green
        fac = green.factor
        lam = fac.lu.solve(fac.A @ (mover.sigma - form.omega))
        for src, dst, s in ((a, far, size), (a, b, size), (-1, far, -1), (a, -1, size),
                            (a, far, 1)):  # the last: one unit split off (or all of a ±1)
            k = mover.k.copy()
            if src >= 0:
                k[form.col_of_face[src]] -= s
            if dst >= 0:
                k[form.col_of_face[dst]] += s
            _, e, _ = form.solve(k)
            d = energy_change(green, lam, src, dst, s, form.P)
            # a net index change meets the regularisation ε of the factorisation (docstring)
            tol = 1e-9 if src >= 0 and dst >= 0 else 1e-6
            assert abs(mover.energy + d - e) < tol * max(1.0, e), (src, dst, s)


def test_refinement_goes_downhill_and_keeps_immovable_faces(tube):
    c = tube.vertices[tube.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])
    a = int(np.argmin((c[:, 2] - 0.8) ** 2 + ang ** 2))
    b = int(np.argmin((c[:, 2] - 1.2) ** 2 + (ang - 1.0) ** 2))
    form, mover = _wale_mover(tube, {a: 1, b: -1})
    nb = face_neighbours(tube)
    form.green.load_z({a, b})  # a mover with cached columns keeps them consistent
    movable = np.ones(tube.n_faces, dtype=bool)
    movable[a] = False  # a keeps its index
    e0 = mover.energy
    log = refine_indices(mover, movable, nb, rounds=10, creations=False)
    kf = form.faces(mover.k)
    assert kf[a] == 1 and log.moves > 0
    assert log.energy_after < log.energy_before == e0
    sigma, e, _ = form.solve(mover.k)  # the mover's state is the true one of its integers
    assert abs(e - log.energy_after) < 1e-9 * max(1.0, e)
    assert np.allclose(mover.sigma, sigma)
    gz = (form.w * (mover.sigma - form.omega)) @ mover.Z
    assert np.allclose(mover.linear_terms, gz)
    assert int(kf.sum()) == 0  # moves and cancellations keep the total index


def test_a_dipole_is_cancelled_within_reach_in_one_round(tube):
    nb = face_neighbours(tube)
    a = 200
    dist = _ring_distance(nb, a)
    b = int(np.nonzero(dist == 3)[0][0])
    everywhere = np.ones(tube.n_faces, dtype=bool)
    form, mover = _wale_mover(tube, {a: 1, b: -1})
    short = refine_indices(mover, everywhere, nb, rounds=1, reach=1, creations=False)
    assert short.cancellations == 0 and np.count_nonzero(form.faces(mover.k)) == 2
    form, mover = _wale_mover(tube, {a: 1, b: -1})
    log = refine_indices(mover, everywhere, nb, rounds=1, reach=3, creations=False)
    assert log.cancellations == 1 and not form.faces(mover.k).any()
    assert log.energy_after < log.energy_before


def test_creations_add_the_indices_a_tapering_band_needs():
    from planner.mesh.load import load_mesh

    mesh = load_mesh(MESHES / "hemisphere-7x32.obj")
    loops = sorted(mesh.loops, key=lambda lp: -lp.length)
    h = harmonic_time(mesh, [loops[0].id], [lp.id for lp in loops[1:]])
    _, ow = guidance_forms(mesh, h)
    period = float(np.median(np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0],
                                            axis=1)))
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    form = S2Form(mesh, compile_system(mesh, cset, "wale", period), ow, energy_weights(mesh))
    k = form.optimise_rest(mesh, np.zeros(form.sys.n_integers, dtype=np.int64))
    sigma, e, _ = form.solve(k)
    nb = face_neighbours(mesh)
    everywhere = np.ones(mesh.n_faces, dtype=bool)
    none = refine_indices(Mover(form, k, sigma, e), everywhere, nb, creations=False)
    assert none.moves == 0 and none.energy_after == e  # no index to move
    mover = Mover(form, k, sigma, e)
    log = refine_indices(mover, everywhere, nb, rounds=8)
    assert log.creations >= 8  # the circumference falls by ~20 periods: wales must end
    assert log.energy_after < 0.5 * e
    kf = form.faces(mover.k)
    assert (kf < 0).sum() > 2 * (kf > 0).sum()  # mostly decreases, as the band narrows


def test_a_double_index_splits_to_cancel_two_single_ones(tube):
    nb = face_neighbours(tube)
    a = 200
    dist = _ring_distance(nb, a)
    c = tube.vertices[tube.faces].mean(axis=1)
    two = np.nonzero(dist == 2)[0]
    # two faces two rings from a, on opposite sides of it
    b1 = int(two[0])
    b2 = int(two[np.argmax(np.linalg.norm(c[two] - c[b1], axis=1))])
    form, mover = _wale_mover(tube, {a: 2, b1: -1, b2: -1})
    log = refine_indices(mover, np.ones(tube.n_faces, dtype=bool), nb, rounds=4,
                         creations=False)
    assert log.cancellations == 2 and not form.faces(mover.k).any()


def test_spreading_leaves_single_units_on_distinct_free_faces(tube):
    nb = face_neighbours(tube)
    a, b = 200, 260
    dist = _ring_distance(nb, a)
    ring1 = [int(f) for f in np.nonzero(dist == 1)[0]]
    # a −3 whose first ring is full (two single −1 and a face that may not receive): its
    # units must go further out, never onto a face the caller keeps
    start = {a: -3, b: 3, ring1[0]: -1, ring1[1]: -1}
    form, mover = _wale_mover(tube, start)
    before = form.faces(mover.k)
    movable = np.ones(tube.n_faces, dtype=bool)
    movable[ring1[2]] = False
    keep = np.nonzero(~movable)[0]
    moved = spread_indices(mover, movable, nb)
    kf = form.faces(mover.k)
    assert moved == 4  # two units off the −3, two off the +3
    assert np.abs(kf).max() == 1 and kf.sum() == before.sum()
    assert (kf == -1).sum() == 5 and (kf == 1).sum() == 3
    assert kf[ring1[0]] == kf[ring1[1]] == -1 and not kf[keep].any()
    assert kf[a] == -1 and kf[b] == 1
    news = np.nonzero((kf != 0) & (before == 0))[0]
    assert all(dist[f] >= 2 for f in news if kf[f] < 0)  # ring 1 had no free face left
    # the mover holds the exact solve of its new integers
    exact, e, _ = form.solve(mover.k)
    assert np.allclose(mover.sigma, exact, atol=1e-8) and mover.energy == pytest.approx(e)
    # nothing to spread: nothing changes
    again = mover.k.copy()
    assert spread_indices(mover, movable, nb) == 0 and np.array_equal(mover.k, again)
