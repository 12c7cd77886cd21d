"""The Knöppel phases solved through the real symmetric form of their Hermitian systems equal
a dense complex solve of the energy ``Σ_e w_e |ψ_j − e^{iθ_e} ψ_i|²`` built here from its
definition (``planner.s2.knoppel``)."""

from __future__ import annotations

import numpy as np

from planner.dec import energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.knoppel import phase_course, phase_wale
from planner.s2.tolerances import PHASE_SHIFT, PHASE_TOL
from planner.timefunction import harmonic_time

P = 0.35


def _dense_laplacian(mesh, omega):
    """The Hessian of Σ_e w_e |ψ_j − z_e ψ_i|² (z_e = e^{2πiω_e/P}), dense."""
    w = energy_weights(mesh)
    L = np.zeros((mesh.n_vertices,) * 2, dtype=complex)
    for (i, j), we, om in zip(mesh.edges, w, omega, strict=True):
        z = np.exp(2j * np.pi * om / P)
        L[i, i] += we
        L[j, j] += we
        L[j, i] -= we * z
        L[i, j] -= we * np.conj(z)
    return L


def _tube():
    mesh = cylinder(rings=7, around=12, radius=1, height=2, jitter=0.25, seed=11)
    h = harmonic_time(mesh, [0], [1])
    return mesh, *guidance_forms(mesh, h)


def test_the_course_phase_is_the_dense_dirichlet_solution():
    mesh, oc, _ = _tube()
    L = _dense_laplacian(mesh, oc)
    psi = np.zeros(mesh.n_vertices, dtype=complex)
    fixed = np.zeros(mesh.n_vertices, dtype=bool)
    for lp in mesh.loops:
        fixed[lp.vertices] = True
        psi[lp.vertices] = 1.0 if lp.id == 0 else -1.0
    free = ~fixed
    psi[free] = np.linalg.solve(L[np.ix_(free, free)], -L[np.ix_(free, fixed)] @ psi[fixed])
    got = phase_course(mesh, oc, P, 0)
    assert np.allclose(got, psi, atol=1e-10)


def test_the_wale_phase_is_the_dense_unit_inverse_iteration():
    mesh, _, ow = _tube()
    L = _dense_laplacian(mesh, ow)
    n = mesh.n_vertices
    M = L + PHASE_SHIFT * np.abs(np.diag(L)).max() * np.eye(n)
    x = np.exp(1j * np.linspace(0, 1, n))
    for _ in range(30):
        y = np.linalg.solve(M, x)
        y /= np.abs(y)
        done = np.abs(y - x).max() < PHASE_TOL
        x = y
        if done:
            break
    got = phase_wale(mesh, ow, P)
    assert np.allclose(np.abs(got), 1.0)
    assert np.allclose(got, x, atol=1e-6)
