"""Weighted least-norm solves under linear equalities, with one factorisation reused.

``min Σ_e w_e (σ_e − ω_e)²  s.t.  A σ = r``. The KKT system ``[W Aᵀ; A 0][σ; −λ] = [Wω; r]``
has a diagonal W block, so it is eliminated exactly: ``σ = ω + W⁻¹Aᵀλ`` with
``S λ = r − Aω``, ``S = A W⁻¹ Aᵀ``. ``S`` is factorised once (sparse LU) for any number of right
sides ``r`` and targets ``ω``.

Redundant rows (Stokes ties face rows to boundary rows; users repeat constraints) make ``S``
singular, so ``S + εI`` is factorised with ``ε = REGULARISATION · max diag S`` and the solve is
refined until the residual stops falling: for a consistent ``r`` this converges to the exact
constrained optimum; for an inconsistent one the residual converges to the part of ``r`` that no
σ can reach (``Π_null(Aᵀ) r``), which is how contradictions are detected and located.

``symmetric=True`` factorises in SuperLU's symmetric mode (minimum-degree ordering of S, no
pivoting, which a positive definite ``S + εI`` does not need): about half the fill of the
default COLAMD ordering, so back-solves are cheaper (S2 asks for many; the solution is the same
up to round-off).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from planner.solve.tolerances import REGULARISATION, TINY

MAX_REFINE = 12


class ConstrainedLeastSquares:
    """Factorisation of ``A W⁻¹ Aᵀ + εI`` for one constraint matrix and weight vector."""

    def __init__(self, A: sp.spmatrix, weights: np.ndarray, symmetric: bool = False):
        self.A = sp.csr_matrix(A)
        self.AT = self.A.T.tocsr()
        w = np.asarray(weights, dtype=float)
        if w.shape != (self.A.shape[1],) or not np.all(w > 0):
            raise ValueError("weights must be one positive number per edge")
        self.winv = 1.0 / w
        S = (self.A @ sp.diags(self.winv) @ self.AT).tocsc()
        n = S.shape[0]
        scale = float(S.diagonal().max()) if n else 1.0
        self.eps = REGULARISATION * max(scale, TINY)
        order = ({"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 0.0,
                  "options": {"SymmetricMode": True}} if symmetric else {"permc_spec": "COLAMD"})
        self.lu = splu((S + self.eps * sp.identity(n, format="csc")).tocsc(),
                       **order) if n else None

    @property
    def n_rows(self) -> int:
        return self.A.shape[0]

    def solve_columns(self, rhs: np.ndarray, atol: float = 0.0
                      ) -> tuple[np.ndarray, np.ndarray]:
        """``solve(0, rhs[:, j])`` for every column j at once (one LU solve per refinement
        step for the columns still refining): (σ (E, K), residuals (rows, K)); each column
        stops refining when its residual is below ``atol`` or stops falling, as in ``solve``."""
        rhs = np.asarray(rhs, dtype=float)
        K = rhs.shape[1]
        sigma = np.zeros((self.A.shape[1], K))
        if self.lu is None or K == 0:
            return sigma, np.zeros((self.n_rows, K))
        r = rhs.copy()
        best = np.full(K, np.inf)
        active = np.arange(K)  # columns still refining (each stops as solve() would)
        for _ in range(MAX_REFINE):
            sigma[:, active] += self.winv[:, None] * (self.AT @ self.lu.solve(r[:, active]))
            r[:, active] = rhs[:, active] - self.A @ sigma[:, active]
            size = np.abs(r[:, active]).max(axis=0) if self.n_rows else np.zeros(len(active))
            go_on = (size > atol) & (size <= 0.5 * best[active])
            best[active] = size
            active = active[go_on]
            if not len(active):
                break
        return sigma, r

    def solve(self, omega: np.ndarray, rhs: np.ndarray, atol: float = 0.0
              ) -> tuple[np.ndarray, np.ndarray]:
        """(σ, residual ``rhs − Aσ``) for the target ``omega`` and right side ``rhs``."""
        sigma = np.array(omega, dtype=float, copy=True)
        if self.lu is None:
            return sigma, np.zeros(0)
        r = rhs - self.A @ sigma
        best = np.inf
        for _ in range(MAX_REFINE):
            sigma += self.winv * (self.AT @ self.lu.solve(r))
            r = rhs - self.A @ sigma
            size = float(np.abs(r).max()) if len(r) else 0.0
            if size <= atol or size > 0.5 * best:
                break
            best = size
        return sigma, r
