"""One S2 form (course or wale): its compiled system, its factorisation cache and the integer
bookkeeping between the system's integer columns and the mesh faces.

Conventions (``planner.constraints``): ``min Σ_e w_e (σ_e − ω_e)²`` s.t. ``A σ + C k = b``; the
integer vector k (``system.n_integers``) holds one free index per face (its column
``col_of_face[f]``, −1 for a face whose index is given) and the few others (boundary-tight
paths, wale closure, user placements). ``faces(k)`` is the per-face view (F,) of k.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.constraints import ConstraintSet, EqualitySystem, FaceIndex
from planner.mesh.record import Mesh
from planner.s2.green import GreenCache
from planner.s2.tolerances import SOLVE_RESIDUAL
from planner.solve import integer_least_squares, reduce_to_integers, solve_form
from planner.solve.s1 import MAX_S1_INTEGERS
from planner.solve.tolerances import CONFLICT_TOL


def with_free_faces(cset: ConstraintSet, n_faces: int) -> ConstraintSet:
    """``cset`` with a free integer index on every face (both forms) that it does not fix."""
    given = {(c.face, c.form) for c in cset.entries if isinstance(c, FaceIndex)}
    free = tuple(FaceIndex(f, None, form, f"s2_index({form} face {f})")
                 for form in ("course", "wale") for f in range(n_faces)
                 if (f, form) not in given)
    return replace(cset, entries=tuple(cset.entries) + free)


class S2Form:
    """One form's system, its ``GreenCache`` (the one factorisation) and the integer
    bookkeeping."""

    def __init__(self, mesh: Mesh, system: EqualitySystem, omega: np.ndarray,
                 weights: np.ndarray):
        self.sys, self.omega, self.w = system, np.asarray(omega, float), weights
        self.P = system.period
        self.col_of_face = np.full(mesh.n_faces, -1, dtype=np.int64)
        fc = np.nonzero(system.integer_faces >= 0)[0]
        self.col_of_face[system.integer_faces[fc]] = fc
        row = np.full(mesh.n_faces, -1, dtype=np.int64)
        has = self.col_of_face >= 0
        row[has] = system.integer_rows[self.col_of_face[has]]
        self.green = GreenCache(system.A, weights, row)

    @property
    def free(self) -> np.ndarray:
        """(F,) bool: the faces whose index is a free integer."""
        return self.col_of_face >= 0

    def integers_from(self, sigma: np.ndarray) -> np.ndarray:
        """k rounded from a form σ closed modulo P (e.g. a Knöppel stripe form)."""
        r = self.sys.integer_rows
        return np.rint((self.sys.A[r] @ sigma - self.sys.b[r]) / self.P).astype(np.int64)

    def faces(self, k: np.ndarray) -> np.ndarray:
        """(F,) index per face of the integers k (given indices where the face has no
        integer)."""
        out = self.sys.face_index.copy()
        has = self.free
        out[has] = k[self.col_of_face[has]]
        return out

    def with_faces(self, k: np.ndarray, kf: np.ndarray) -> np.ndarray:
        """k with its face integers replaced by the per-face indices ``kf`` (F,)."""
        out = k.copy()
        has = self.free
        out[self.col_of_face[has]] = kf[has]
        return out

    def optimise_rest(self, mesh: Mesh, k: np.ndarray) -> np.ndarray:
        """k with the face integers kept and the few others (boundary-tight paths, wale
        closure, user placements) re-solved exactly by S1 (``planner.solve.solve_form``)."""
        faces = np.nonzero(self.sys.integer_faces >= 0)[0]
        if len(faces) == self.sys.n_integers:
            return k
        fixed = self.sys.fix_integers({int(c): int(k[c]) for c in faces})
        rest = self._rest_on_own_factor(fixed)
        if rest is None:  # S1 itself: coupled rows, a conflict (it says which) or too many
            sol = solve_form(mesh, self.omega, self.w, fixed, self.P)
            rest = {lab: sol.integers[lab] for lab in fixed.integer_labels}
        out = k.copy()
        for c, lab in enumerate(self.sys.integer_labels):
            if self.sys.integer_faces[c] < 0:
                out[c] = rest[lab]
        return out

    def _rest_on_own_factor(self, fixed: EqualitySystem) -> dict[str, int] | None:
        """S1's exact search for the integers left in ``fixed`` on this form's factorisation
        (``fixed`` keeps the matrix A: fixing integers moves them into b only), so S1 does not
        factorise the same S again; None where S1's own handling is needed (coupled rows, a
        contradiction, more than ``MAX_S1_INTEGERS``). Same steps as ``solve_form``'s
        uncoupled path, on the identical factorisation: the same integers."""
        if fixed.n_integers > MAX_S1_INTEGERS:
            return None
        factor = self.green.factor
        red = reduce_to_integers(fixed, self.omega, self.w, factor)
        tol = CONFLICT_TOL * self.P
        if red.coupled or np.abs(red.res0).max(initial=0.0) > tol:
            return None
        H = 0.5 * (red.H + red.H.T)
        k_hat = np.linalg.solve(H, -red.g) if fixed.n_integers else np.zeros(0)
        k = integer_least_squares(H, k_hat).k
        _, res = factor.solve(self.omega, fixed.b - fixed.C @ k.astype(float),
                              SOLVE_RESIDUAL * self.P)
        if np.abs(res).max(initial=0.0) > tol:
            return None
        return {lab: int(v) for lab, v in zip(fixed.integer_labels, k, strict=True)}

    def solve(self, k: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(σ, objective, max residual) with every integer fixed to k (refined solve)."""
        rhs = self.sys.b - self.sys.C @ k.astype(float)
        sigma, res = self.green.factor.solve(self.omega, rhs, SOLVE_RESIDUAL * self.P)
        d = sigma - self.omega
        return sigma, float(d @ (self.w * d)), float(np.abs(res).max(initial=0.0))
