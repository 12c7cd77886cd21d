"""The one factorisation of an S2 form and what S2 caches on it (``GreenCache``).

Conventions (``planner.solve.factor``): one form's rows ``A σ = r`` with ``r = b − C k``, edge
weights W (diagonal, ``w_e > 0``), ``S = A W⁻¹ Aᵀ + εI`` factorised once (sparse LU). Its
inverse is the Green's function ``G = S⁻¹``. A face f's integer enters the right side of its
face row ``row(f)`` as ``P k_f``, so a change of integers changes σ by
``Δσ = W⁻¹Aᵀ G Δr`` and the energy by ``ΔE = 2 λ·Δr + Δσ·WΔσ`` with the potential
``λ = G A(σ − ω)`` (``planner.s2.refine`` and ``planner.s2.mover`` use these identities).

What is cached, per face f that asks (one back-solve ``G e_row(f)`` each, the first time):

* ``z_f = W⁻¹AᵀG e_row(f)`` (E floats): the change of σ per unit of the face row's right side;
  stored as the columns of one array ``Z`` (grown by doubling) with ``zcol[f]`` its column.
* ``g_f = G e_row(f)`` (n_rows floats) and its diagonal entry ``G_ff``: the Green's column,
  kept until ``forget`` drops it (the diagonal entries are always kept).

The factorisation is SuperLU's symmetric mode (``ConstrainedLeastSquares(symmetric=True)``).

Invalidation: never. S depends on the system matrix and the weights only, never on the
integers, σ or ω, so every cached column stays valid as long as the form (one cache per form,
created with it). Cost: the factorisation once (at construction), one back-solve per face
column first asked (``solves`` counts them), E floats of memory per ``z`` column and n_rows per
kept ``g`` column; ``potential`` is one back-solve per call.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import scipy.sparse as sp

from planner.solve import ConstrainedLeastSquares


class GreenCache:
    """Factorisation of one form's ``S`` and the face columns of ``G = S⁻¹`` (module docstring).

    ``row_of_face`` (F,) is each face's integer row (−1: the face has no free integer)."""

    def __init__(self, A: sp.spmatrix, weights: np.ndarray, row_of_face: np.ndarray):
        # symmetric mode: half the fill of COLAMD, so every back-solve below is cheaper
        self.factor = ConstrainedLeastSquares(A, weights, symmetric=True)
        self.row_of_face = np.asarray(row_of_face, dtype=np.int64)
        self.solves = 0  # back-solves spent on face columns so far
        self.zcol: dict[int, int] = {}  # face → its column of Z
        self._z = np.zeros((self.factor.A.shape[1], 0))  # grown by doubling
        self._zrows = np.zeros(0, dtype=np.int64)  # the face row of each column
        self._zm = 0
        self._g: dict[int, np.ndarray] = {}
        self._diag: dict[int, float] = {}

    @property
    def n_rows(self) -> int:
        return self.factor.n_rows

    # -- z columns (edge space) ------------------------------------------------------------
    @property
    def Z(self) -> np.ndarray:
        """(E, m): the cached z columns, in the order faces first asked."""
        return self._z[:, :self._zm]

    @property
    def zrows(self) -> np.ndarray:
        """(m,): the face row of each column of ``Z``."""
        return self._zrows[:self._zm]

    def load_z(self, faces: Iterable[int]) -> None:
        """Make sure every face of ``faces`` has its z column (one back-solve per new face)."""
        need = sorted({int(f) for f in faces} - self.zcol.keys())
        if not need:
            return
        fac = self.factor
        rows = self.row_of_face[need]
        # one right side at a time: SuperLU's many-column solve was ~15× slower here
        Y = np.empty((fac.n_rows, len(need)))
        for n, f in enumerate(need):
            g = self._g.get(f)
            Y[:, n] = g if g is not None else self._solve_unit(int(rows[n]))
        base, self._zm = self._zm, self._zm + len(need)
        if self._zm > self._z.shape[1]:
            grown = np.zeros((self._z.shape[0], max(self._zm, 2 * self._z.shape[1])))
            grown[:, :base] = self._z[:, :base]
            self._z = grown
        self._z[:, base:self._zm] = fac.winv[:, None] * (fac.AT @ Y)
        if self._zm > len(self._zrows):
            self._zrows = np.concatenate([self._zrows, np.zeros(self._z.shape[1]
                                                                - len(self._zrows), np.int64)])
        self._zrows[base:self._zm] = rows
        for n, f in enumerate(need):
            self.zcol[f] = base + n

    def z_columns(self, faces: Iterable[int]) -> np.ndarray:
        """Column indices into ``Z`` of ``faces`` (all loaded before: ``load_z``)."""
        return np.array([self.zcol[int(f)] for f in faces], dtype=np.int64)

    # -- Green's columns (row space) -------------------------------------------------------
    def column(self, f: int) -> np.ndarray:
        """``g_f = G e_row(f)`` (n_rows,), cached until ``forget``."""
        c = self._g.get(f)
        if c is None:
            c = self._solve_unit(int(self.row_of_face[f]))
            self._g[f] = c
            self._diag[f] = float(c[self.row_of_face[f]])
        return c

    def diag(self, f: int) -> float:
        """``G_ff`` (kept once computed)."""
        if f not in self._diag:
            self.column(f)
        return self._diag[f]

    def forget(self, keep: set[int]) -> None:
        """Drop the Green's columns of faces not in ``keep`` (memory; diagonals stay)."""
        for f in [f for f in self._g if f not in keep]:
            del self._g[f]

    # -- per state -------------------------------------------------------------------------
    def potential(self, sigma: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """``λ = G A(σ − ω)`` (n_rows,): one back-solve (not counted in ``solves``)."""
        fac = self.factor
        return fac.lu.solve(fac.A @ (sigma - omega))

    def _solve_unit(self, row: int) -> np.ndarray:
        e = np.zeros(self.n_rows)
        e[row] = 1.0
        self.solves += 1
        return self.factor.lu.solve(e)
