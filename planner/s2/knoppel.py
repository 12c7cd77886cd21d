"""Knöppel-style start for S2: a stripe phase ψ: V → C whose angle follows a guidance form.

With ``θ_e = 2π ω_e / P`` on the canonical edge i→j, ψ minimises
``Σ_e w_e |ψ_j − e^{iθ_e} ψ_i|²`` (clamped cotan weights ``planner.dec.energy_weights``):

* course form: Dirichlet values ψ = 1 on the root loop and ψ = −1 on every other loop, so the
  boundaries sit at α ≡ 0 and α ≡ P/2 (boundary-aligned and tight, (6b) and (6e));
* wale form: no boundary values. Knöppel et al. 2015 take the smallest eigenvector of the
  Hermitian connection Laplacian L (``unit=False``: plain inverse iteration). Its magnitude
  fades where the holonomy (the curl of ω, i.e. how fast the circumference of the level sets
  changes) is dense, and its zeros crowd there: on a band that narrows from 29 to 7.5 periods
  all 21 decreases sat in its top third and the rows below had 10–30 % too few stitches.
  By default (``unit=True``) every inverse-iteration step is projected back onto |ψ_i| = 1
  (``ψ ← L⁻¹ψ / |L⁻¹ψ|`` per vertex, a projected power method for the same energy over unit
  phases): with the magnitude pinned, a zero costs the same wherever it sits, so the
  singular faces follow the curl density and spread over the height (wale energy of the
  band 0.61 → 0.18, bunny 1006 → 754 at P = median edge). ``iterations`` bounds the steps; the
  iteration stops early once no vertex's phase moves by more than ``PHASE_TOL``.

Both phases solve Hermitian positive definite systems (the Dirichlet block of L; L plus a small
shift). They are factorised as the real symmetric system ``[[Re L, −Im L], [Im L, Re L]]``
of twice the size (``_hermitian_factor``): SuperLU's complex factorisation was 20–30× slower
than the real one here (6 s against 0.23 s CPU on a 16k-face tube, 30 s against 0.95 s at
64k), and with a symmetric minimum-degree ordering and no pivoting (none is needed for a
positive definite matrix) the fill is half that of the default COLAMD ordering.

The stripe form is then ``σ_e = ω_e + (P/2π)·wrap(arg ψ_j − arg ψ_i − θ_e)``: closed modulo P
by construction, so every face gets an integer index ``k_f = (d1σ)_f / P`` (the singular faces
are where ψ winds about a zero). S2 takes these integers as its rounding (see ``strategy``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from planner.dec import d1, energy_weights
from planner.mesh.record import Mesh
from planner.s2.tolerances import PHASE_SHIFT, PHASE_TOL, TINY


def _hermitian_factor(L: sp.spmatrix) -> Callable[[np.ndarray], np.ndarray]:
    """``b ↦ L⁻¹b`` for a Hermitian positive definite L (module docstring: the real form)."""
    L = sp.csc_matrix(L)
    n = L.shape[0]
    M = sp.bmat([[L.real, -L.imag], [L.imag, L.real]], format="csc")
    lu = splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
              options={"SymmetricMode": True})

    def solve(b: np.ndarray) -> np.ndarray:
        y = lu.solve(np.concatenate([b.real, b.imag]))
        return y[:n] + 1j * y[n:]

    return solve


def _connection_laplacian(mesh: Mesh, omega: np.ndarray, period: float) -> sp.csc_matrix:
    w = energy_weights(mesh)
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    z = np.exp(1j * 2 * np.pi * omega / period)
    n = mesh.n_vertices
    diag = np.bincount(i, w, minlength=n) + np.bincount(j, w, minlength=n)
    rows = np.concatenate([np.arange(n), j, i])
    cols = np.concatenate([np.arange(n), i, j])
    vals = np.concatenate([diag.astype(complex), -w * z, -w * np.conj(z)])
    return sp.csc_matrix((vals, (rows, cols)), shape=(n, n))


def phase_course(mesh: Mesh, omega: np.ndarray, period: float, root_loop: int = 0
                 ) -> np.ndarray:
    L = _connection_laplacian(mesh, omega, period).tocsr()
    fixed = np.zeros(mesh.n_vertices, dtype=bool)
    psi = np.zeros(mesh.n_vertices, dtype=complex)
    for lp in mesh.loops:
        fixed[lp.vertices] = True
        psi[lp.vertices] = 1.0 if lp.id == root_loop else -1.0
    free = np.nonzero(~fixed)[0]
    if len(free):
        Lff = L[free][:, free].tocsc()
        rhs = -(L[free][:, fixed] @ psi[fixed])
        psi[free] = _hermitian_factor(Lff)(rhs)
    return psi


def phase_wale(mesh: Mesh, omega: np.ndarray, period: float, iterations: int = 30,
               unit: bool = True) -> np.ndarray:
    """Wale phase ψ (V,): inverse iteration on the connection Laplacian (module docstring);
    with ``unit`` every iterate is projected onto |ψ_i| = 1 before the next solve."""
    L = _connection_laplacian(mesh, omega, period)
    n = mesh.n_vertices
    shift = PHASE_SHIFT * float(np.abs(L.diagonal()).max())
    solve = _hermitian_factor(L + shift * sp.identity(n, format="csc"))
    x = np.exp(1j * np.linspace(0, 1, n))
    for _ in range(iterations):
        y = solve(x)
        if unit:
            y /= np.maximum(np.abs(y), TINY)
            done = float(np.abs(y - x).max()) < PHASE_TOL
        else:
            y /= np.linalg.norm(y)
            done = False
        x = y
        if done:
            break
    return x


def stripe_form(mesh: Mesh, omega: np.ndarray, psi: np.ndarray, period: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """(σ (E,), k (F,) int) of the phase ψ (module docstring)."""
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    theta = 2 * np.pi * omega / period
    turn = np.angle(psi[j] * np.conj(psi[i]) * np.exp(-1j * theta))
    sigma = omega + period / (2 * np.pi) * turn
    k = np.rint(d1(mesh) @ sigma / period).astype(np.int64)
    return sigma, k
