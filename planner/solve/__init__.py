"""Solving the spinning forms: ``min Σ_e w_e (σ_e − ω_e)²`` s.t. ``A σ + C k = b``, k integer.

Conventions: σ, ω are 1-forms on canonical edges (``planner.mesh.record``); ``w`` are the clamped
cotan weights (``planner.dec.energy_weights``); periods are lengths in mesh units; on every face
``d1σ = P·k_f`` (k_f = 0 unless given or free). The system comes from
``planner.constraints.compile_system``.

Public API

* ``solve_s1(mesh, omega_c, omega_w, constraints, period_c, period_w, *, weights=None,
  progress=no_progress) -> S1Solution`` (``.course``, ``.wale``: ``FormSolution``; and the two
  compiled systems).
* ``solve_form(mesh, omega, weights, system, period, *, progress, deadline_s=10.0)
  -> FormSolution``: one form, exact (S1; ``planner.solve.s1``) unless the integer search
  runs past ``deadline_s``. ``FormSolution`` holds sigma (E,), k_faces (F,), integers by label,
  objective, lower_bound (continuous relaxation), n_integers, seconds, max_residual,
  integrality_error, proven_optimal, nodes, proven_lower_bound (no integer point does better),
  stopped_by ("", "deadline", "node cap" or the coupled-rows case), search_seconds, ``gap``
  and ``proof_note()`` (the line ``plan`` logs).
* Pieces for S2 (many integers): ``ConstrainedLeastSquares(A, weights)`` — one factorisation of
  the eliminated KKT system, ``.solve(omega, rhs)`` for any right side;
  ``reduce_to_integers(system, omega, weights, factor)`` — σ*(k) = σ0 + G k and the quadratic
  J(k); ``solve_relaxed(system, omega, weights, factor=None)`` with
  ``relaxed_factor(system, weights)`` — continuous relaxation, integers real;
  ``EqualitySystem.fix_integers({col: value})`` — fix some integers, relax the rest;
  ``integer_least_squares(H, c, max_nodes, deadline_s)`` — ``min_k (k−c)ᵀH(k−c)`` over Z^n
  (LLL + Schnorr–Euchner; ``IntegerLeastSquares`` with ``complete``, ``lower_bound``,
  ``stopped_by``); ``lll_reduce(B)`` / ``planner.solve.reduction.lll(B)`` — LLL (δ = 0.99)
  with in-place Gram–Schmidt updates. Tolerances: ``planner.solve.tolerances``.
"""

from planner.solve.factor import ConstrainedLeastSquares
from planner.solve.lattice import IntegerLeastSquares, integer_least_squares, lll_reduce
from planner.solve.relaxed import RelaxedSolution, relaxed_factor, solve_relaxed
from planner.solve.s1 import (
    FormSolution,
    IntegerReduction,
    S1Solution,
    reduce_to_integers,
    solve_form,
    solve_s1,
)

__all__ = [
    "ConstrainedLeastSquares", "FormSolution", "IntegerLeastSquares", "IntegerReduction",
    "RelaxedSolution", "S1Solution", "integer_least_squares", "lll_reduce", "reduce_to_integers",
    "relaxed_factor", "solve_form", "solve_relaxed", "solve_s1",
]
