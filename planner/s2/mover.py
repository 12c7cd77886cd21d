"""Exact scoring and application of integer moves on one S2 form (``Mover``).

A move (``Move``) sets some faces' indices to new values. Changing face f's index by Δk_f
changes its face row's right side by ``P Δk_f``, so σ changes by ``Δσ = Σ_f P Δk_f z_f`` with
``z_f = W⁻¹AᵀS⁻¹e_row(f)`` (the form's ``GreenCache``; it depends on no integer, so one
back-solve per face for the whole run) and the energy ``E = Σ w(σ−ω)²`` by exactly
``ΔE = 2 Σ_f P Δk_f λ_row(f) + Δσ·WΔσ`` with the potential ``λ = S⁻¹A(σ−ω)`` (``W(σ−ω)·z_f =
λ_row(f)``, S symmetric): one back-solve per accepted state, all candidates scored at once.
The scores use the unrefined factorisation (relative error ~ its ε); the caller re-solves
the accepted state with refinement (``S2Form.solve``) when it needs the exact σ.

Cost: a move's balance of the cycles (``unbalanced``) is integers only; its energy needs the z
column of each of its faces (a back-solve the first time a face is asked), so ``best`` scores
energies only for the moves whose (unbalanced, cancellation first) class is the best, the only
ones the energy orders. Each move's energy is its own row of Δσ and its own sum over the
edges: the bits do not depend on the moves scored with it, so scoring fewer (or more) moves
per call cannot change a pick or break a tie differently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.s2.cycles import HelixCycle
from planner.s2.form import S2Form

# moves whose Δσ rows are formed at once: (rows, E) arrays that stay in cache (measured on
# the bunny, E = 8781: 16 rows score 128 moves 4x faster than all 128 rows at once)
SCORE_ROWS = 16


@dataclass(frozen=True)
class Move:
    """Set each face of ``change`` to its new index; ``note`` says what and why (the log)."""

    note: str
    change: dict[int, int]

    @property
    def is_cancellation(self) -> bool:
        return self.note.startswith("cancel")


@dataclass(frozen=True)
class Pick:
    """The best of a set of moves: the move, the cycles it leaves unbalanced (total
    ``|Σ_R k|``), its exact energy and its sort key."""

    move: Move
    unbalanced: int
    energy: float
    key: tuple

    @property
    def note(self) -> str:
        return self.move.note

    @property
    def change(self) -> dict[int, int]:
        return self.move.change


class Mover:
    """One form's integer state (k, σ, energy, potential λ), scoring and applying moves."""

    def __init__(self, form: S2Form, k: np.ndarray, sigma: np.ndarray, energy: float):
        self.form, self.k, self.sigma, self.energy = form, k.copy(), sigma.copy(), energy
        self.removed: list[dict[int, int]] = []  # pure removals (cancellations) applied
        self.lam = form.green.potential(self.sigma, form.omega)

    @property
    def Z(self) -> np.ndarray:
        """The form's cached z columns (``GreenCache.Z``)."""
        return self.form.green.Z

    @property
    def linear_terms(self) -> np.ndarray:
        """``W(σ−ω)·z`` per cached column of ``Z``, for the current σ (from λ)."""
        return self.lam[self.form.green.zrows]

    def set_state(self, k: np.ndarray, sigma: np.ndarray, energy: float) -> None:
        """Take a new state (e.g. an exact re-solve); the potential follows σ."""
        self.k, self.sigma, self.energy = k, sigma, energy
        self.lam = self.form.green.potential(self.sigma, self.form.omega)

    def best(self, moves: list[Move], cycles: list[HelixCycle], prefer_cancel: bool = False,
             force: bool = False) -> Pick | None:
        """The move with the fewest unbalanced cycles, then (with ``prefer_cancel``) a pair
        cancellation, then the lowest energy (the first of equal ones); with ``force`` a
        cancellation comes first."""
        if not moves:
            return None
        unbalanced = self.unbalanced(moves, cycles)
        first = np.array([0 if prefer_cancel and m.is_cancellation else 1 for m in moves])
        a, b = (first, unbalanced) if force else (unbalanced, first)  # primary, secondary
        # the energy only orders the moves of the best (a, b) class: only those are scored
        # (a z column costs a back-solve per new face)
        top = np.flatnonzero(a == a.min())
        top = top[b[top] == b[top].min()]
        e = self.energies([moves[i] for i in top])
        j = int(np.argsort(e, kind="stable")[0])
        i = int(top[j])
        return Pick(moves[i], int(unbalanced[i]), float(e[j]), (a[i], b[i], e[j]))

    def energies(self, moves: list[Move]) -> np.ndarray:
        """(n,): the exact energy of each move on the current state (module docstring).

        Each move is scored on its own (its own row of Δσ, its own sum over the edges), so a
        move's score does not depend on which other moves are scored with it: scoring many
        in one call gives the bits that scoring each alone gives."""
        form, green = self.form, self.form.green
        if not moves:
            return np.zeros(0)
        face, dvi = self._padded(moves)
        n, width = face.shape
        green.load_z(face.ravel())
        col = green.z_columns(face.ravel()).reshape(n, width)
        step = form.P * dvi.astype(float)
        lam = self.lam[green.zrows[col]]
        quad = np.empty(n)
        for lo in range(0, n, SCORE_ROWS):
            c, s = col[lo:lo + SCORE_ROWS], step[lo:lo + SCORE_ROWS]
            # (rows, E): Δσ per move, one contiguous row each (the cache holds z as rows)
            d = sum(green.z_rows(c[:, j]) * s[:, j, None] for j in range(width))
            quad[lo:lo + SCORE_ROWS] = np.einsum("ne,ne->n", d, d * form.w)
        return self.energy + 2.0 * (lam * step).sum(axis=1) + quad

    def unbalanced(self, moves: list[Move], cycles: list[HelixCycle]) -> np.ndarray:
        """(n,) int: the total ``|Σ_R k|`` over the cycles' regions after each move (0: every
        cycle balanced; integers only, no back-solve)."""
        if not cycles or not moves:
            return np.zeros(len(moves), dtype=np.int64)
        face, dvi = self._padded(moves)
        regions = np.array([c.region for c in cycles], dtype=np.int64)
        sums = regions @ self.form.faces(self.k)
        new_sums = sums[:, None] + sum(regions[:, face[:, j]] * dvi[:, j]
                                       for j in range(face.shape[1]))
        return np.abs(new_sums).sum(axis=0)

    def _padded(self, moves: list[Move]) -> tuple[np.ndarray, np.ndarray]:
        """(faces (n, width), index changes (n, width)) of the moves, each padded to the
        widest with its first face and a change of 0 (a padded slot changes nothing)."""
        kf = self.form.faces(self.k)
        n, width = len(moves), max(len(m.change) for m in moves)
        face = np.zeros((n, width), dtype=np.int64)
        new = np.zeros((n, width), dtype=np.int64)
        sizes = np.zeros(n, dtype=np.int64)
        for i, m in enumerate(moves):
            c = sizes[i] = len(m.change)
            face[i, :c] = list(m.change)
            face[i, c:] = face[i, 0]
            new[i, :c] = list(m.change.values())
        pad = np.arange(width)[None, :] >= sizes[:, None]
        return face, np.where(pad, 0, new - kf[face])

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, float]:
        return self.k.copy(), self.sigma.copy(), self.energy

    def restore(self, snap: tuple[np.ndarray, np.ndarray, float]) -> None:
        """Back to a ``snapshot`` (the potential recomputed)."""
        self.set_state(snap[0].copy(), snap[1].copy(), snap[2])

    def apply(self, change: dict[int, int], energy: float) -> None:
        """Take a scored move (``energy``: its score from ``best``)."""
        form = self.form
        kf = form.faces(self.k)
        fs = list(change)
        if all(v == 0 for v in change.values()):
            self.removed.append({f: int(kf[f]) for f in fs})
        dv = np.array([change[f] - int(kf[f]) for f in fs], dtype=float)
        form.green.load_z(fs)
        d = form.green.z_rows(form.green.z_columns(fs)).T @ (form.P * dv)
        for f in fs:
            self.k[form.col_of_face[f]] = change[f]
        self.sigma += d
        self.energy = energy
        self.lam = form.green.potential(self.sigma, form.omega)

    def take(self, pick: Pick) -> str:
        """Apply a pick; returns its log line."""
        self.apply(pick.change, pick.energy)
        return f"{pick.note} (energy {pick.energy:.6g})"
