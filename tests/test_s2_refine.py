"""Local refinement of stripe indices: exact move scores, downhill only, immovable faces kept."""

from __future__ import annotations

import numpy as np

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.refine import _deltas, face_neighbours, refine_indices
from planner.s2.strategy import _Form, _Mover, _with_free_faces
from planner.timefunction import harmonic_time

PW = 0.2


def _wale_mover(mesh, start: dict[int, int]):
    h = harmonic_time(mesh, [0], [1])
    _, ow = guidance_forms(mesh, h)
    cset = _with_free_faces(ConstraintSet(), mesh.n_faces)
    form = _Form(mesh, compile_system(mesh, cset, "wale", PW), ow, energy_weights(mesh))
    k = np.zeros(form.sys.n_integers, dtype=np.int64)
    for f, v in start.items():
        k[form.col_of_face[f]] = v
    k = form.optimise_rest(mesh, k)
    sigma, e, _ = form.solve(k)
    return form, _Mover(form, k, sigma, e)


def test_face_neighbours_share_an_edge_or_a_vertex():
    mesh = cylinder(rings=6, around=8, radius=1, height=1)
    nb = face_neighbours(mesh).toarray()
    assert np.array_equal(nb, nb.T) and nb.diagonal().all()
    f = 20
    shared = [len(set(mesh.faces[f]) & set(mesh.faces[g])) for g in np.nonzero(nb[f])[0]]
    assert sorted(shared) == [2, 2, 2, 3]  # three edge neighbours and the face itself
    nv = face_neighbours(mesh, by_vertex=True).toarray()
    assert (nv >= nb).all() and nv[f].sum() > nb[f].sum()


def test_scored_energy_changes_are_exact_and_refinement_goes_downhill():
    mesh = cylinder(rings=16, around=24, radius=1, height=2, jitter=0.2, seed=3)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    ang = np.arctan2(c[:, 1], c[:, 0])
    a = int(np.argmin((c[:, 2] - 0.8) ** 2 + ang ** 2))
    b = int(np.argmin((c[:, 2] - 0.9) ** 2 + (ang - 0.4) ** 2))  # a close ±1 dipole
    form, mover = _wale_mover(mesh, {a: 1, b: -1})
    nb = face_neighbours(mesh)
    g = int(next(x for x in nb.indices[nb.indptr[a]:nb.indptr[a + 1]] if x != a))
    mover._load({a, b, g})
    dl = _deltas(mover, np.array([[a, g, 1], [a, b, 1]]), form.P)
    for (src, dst), d in zip(((a, g), (a, b)), dl, strict=True):
        k = mover.k.copy()
        k[form.col_of_face[dst]] += 1
        k[form.col_of_face[src]] = 0
        _, e, _ = form.solve(k)
        assert abs(mover.energy + d - e) < 1e-9 * max(1.0, e)
    movable = np.ones(mesh.n_faces, dtype=bool)
    movable[a] = False  # a keeps its index
    e0 = mover.energy
    log = refine_indices(mover, movable, nb, rounds=10)
    kf = form.faces(mover.k)
    assert kf[a] == 1
    assert log.energy_after <= log.energy_before == e0
    _, e, _ = form.solve(mover.k)  # the mover's energy is the true one of its integers
    assert abs(e - log.energy_after) < 1e-9 * max(1.0, e)
    assert int(kf.sum()) == 0  # moves and cancellations keep the total index


def test_a_dipole_with_free_ends_is_cancelled():
    mesh = cylinder(rings=16, around=24, radius=1, height=2, jitter=0.2, seed=3)
    nb = face_neighbours(mesh)
    a = 200
    b = int(next(x for x in nb.indices[nb.indptr[a]:nb.indptr[a + 1]] if x != a))
    form, mover = _wale_mover(mesh, {a: 1, b: -1})
    log = refine_indices(mover, np.ones(mesh.n_faces, dtype=bool), nb)
    assert log.cancellations == 1 and not form.faces(mover.k).any()
    assert log.energy_after < log.energy_before
