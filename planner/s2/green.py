"""The one factorisation of an S2 form and what S2 caches on it (``GreenCache``).

Conventions (``planner.solve.factor``): one form's rows ``A σ = r`` with ``r = b − C k``, edge
weights W (diagonal, ``w_e > 0``), ``S = A W⁻¹ Aᵀ + εI`` factorised once (sparse LU). Its
inverse is the Green's function ``G = S⁻¹``. A face f's integer enters the right side of its
face row ``row(f)`` as ``P k_f``, so a change of integers changes σ by
``Δσ = W⁻¹Aᵀ G Δr`` and the energy by ``ΔE = 2 λ·Δr + Δσ·WΔσ`` with the potential
``λ = G A(σ − ω)`` (``planner.s2.refine`` and ``planner.s2.mover`` use these identities).

What is cached, per face f that asks (one back-solve ``G e_row(f)`` each, the first time):

* ``z_f = W⁻¹AᵀG e_row(f)`` (E floats): the change of σ per unit of the face row's right side;
  ``Z`` (E, m) with ``zcol[f]`` its column. Stored transposed, one contiguous row per face,
  in blocks of ``Z_BLOCK`` rows (``z_rows`` gathers them): a move reads its faces' whole rows
  instead of a few entries of every row, a new face writes one row, and growing never copies
  what is cached.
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

Z_BLOCK = 128  # z rows per storage block


class GreenCache:
    """Factorisation of one form's ``S`` and the face columns of ``G = S⁻¹`` (module docstring).

    ``row_of_face`` (F,) is each face's integer row (−1: the face has no free integer)."""

    def __init__(self, A: sp.spmatrix, weights: np.ndarray, row_of_face: np.ndarray):
        # symmetric mode: half the fill of COLAMD, so every back-solve below is cheaper
        self.factor = ConstrainedLeastSquares(A, weights, symmetric=True)
        self.row_of_face = np.asarray(row_of_face, dtype=np.int64)
        self.solves = 0  # back-solves spent on face columns so far
        self.zcol: dict[int, int] = {}  # face → its column of Z
        self._zcol = np.full(len(self.row_of_face), -1, dtype=np.int64)  # zcol as an array
        self._zblocks: list[np.ndarray] = []  # Z transposed, Z_BLOCK rows each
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
        """(E, m): the cached z columns, in the order faces first asked (a copy)."""
        return self.ZT.T

    @property
    def ZT(self) -> np.ndarray:
        """(m, E): ``Z`` transposed (a copy; ``z_rows`` reads a few rows without one)."""
        return self.z_rows(np.arange(self._zm))

    def z_rows(self, cols: np.ndarray) -> np.ndarray:
        """(len(cols), E): rows ``cols`` of ``ZT`` (column indices from ``z_columns``)."""
        cols = np.asarray(cols, dtype=np.int64)
        block, at = np.divmod(cols, Z_BLOCK)
        if len(cols) and block.min() == block.max():
            return self._zblocks[int(block[0])][at]
        out = np.empty((len(cols), self.factor.A.shape[1]))
        for b in np.unique(block).tolist():
            here = block == b
            out[here] = self._zblocks[b][at[here]]
        return out

    @property
    def zrows(self) -> np.ndarray:
        """(m,): the face row of each column of ``Z``."""
        return self._zrows[:self._zm]

    def load_z(self, faces: Iterable[int] | np.ndarray) -> None:
        """Make sure every face of ``faces`` has its z column (one back-solve per new face)."""
        faces = np.fromiter(faces, dtype=np.int64) if not isinstance(faces, np.ndarray) \
            else faces.astype(np.int64, copy=False).ravel()
        need = np.unique(faces[self._zcol[faces] < 0])  # sorted, as the faces are solved
        if not len(need):
            return
        fac = self.factor
        rows = self.row_of_face[need]
        # one right side at a time: SuperLU's many-column solve was ~15× slower here (and
        # rounds differently from the one-column solve)
        Y = np.empty((fac.n_rows, len(need)))
        for n, f in enumerate(need.tolist()):
            g = self._g.get(f)
            Y[:, n] = g if g is not None else self._solve_unit(int(rows[n]))
        base, self._zm = self._zm, self._zm + len(need)
        while len(self._zblocks) * Z_BLOCK < self._zm:
            self._zblocks.append(np.empty((Z_BLOCK, self.factor.A.shape[1])))
        if self._zm > len(self._zrows):
            self._zrows = np.concatenate([self._zrows, np.zeros(len(self._zblocks) * Z_BLOCK
                                                                - len(self._zrows), np.int64)])
        zt = (fac.AT @ Y).T * fac.winv
        for c in range(base, self._zm):  # row by row: the new rows may span two blocks
            self._zblocks[c // Z_BLOCK][c % Z_BLOCK] = zt[c - base]
        self._zrows[base:self._zm] = rows
        cols = np.arange(base, self._zm)
        self._zcol[need] = cols
        self.zcol.update(zip(need.tolist(), cols.tolist(), strict=True))

    def z_columns(self, faces: Iterable[int] | np.ndarray) -> np.ndarray:
        """Column indices into ``Z`` (rows of ``ZT``) of ``faces`` (all loaded before:
        ``load_z``)."""
        faces = np.asarray(faces if isinstance(faces, np.ndarray) else list(faces),
                           dtype=np.int64)
        cols = self._zcol[faces]
        if (cols < 0).any():
            raise KeyError(f"faces {faces[cols < 0].tolist()} have no z column yet: "
                           "GreenCache.load_z them first")
        return cols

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
