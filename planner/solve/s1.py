"""Strategy S1 (paper §4.1): fixed singular faces and indices, few integers, proven optimal.

Problem for one form: ``min_{σ, k} Σ_e w_e (σ_e − ω_e)²  s.t.  A σ + C k = b, k ∈ Z^K``
(``planner.constraints.system``). Method:

1. Factorise once (``ConstrainedLeastSquares``). For fixed k the optimum ``σ*(k)`` is affine:
   ``σ*(k) = σ_0 + G k`` with ``σ_0`` the solve for ``b`` and ``G_j`` the solve for ``−C_j``
   (ω = 0) — K + 1 back-substitutions.
2. The energy is then a convex quadratic ``J(k) = J(k̂) + (k − k̂)ᵀ H (k − k̂)``, ``H = GᵀWG``;
   ``k̂`` (continuous relaxation) gives the lower bound ``J(k̂)``.
3. The integer optimum is found exactly by LLL + Schnorr–Euchner enumeration
   (``planner.solve.lattice``); ``σ`` is re-solved for that k and every row's residual checked.
   The search has a deadline (``deadline_s``, default ``DEFAULT_S1_DEADLINE_S``): when it runs
   out the result is the best point found, ``proven_optimal`` is False, ``stopped_by`` says why
   and ``proven_lower_bound`` is a proven lower bound on the integer optimum's objective
   (continuous relaxation plus the search's frontier bound), so ``gap`` is honest.

Rows the factorisation cannot satisfy for k = 0 while no integer column can change that are a
contradiction (``ConstraintConflictError`` naming the rows). When integer columns themselves are
tied by dependent rows (e.g. free face indices plus boundary alignment on every loop, Stokes),
the tie ``M k = −n₀`` is enforced by a large exact-penalty term; that case is solved but not
flagged ``proven_optimal`` (``tests/test_solve_exact.py``: above the optimum in 5 of 40 exact
cases, by at most 8 %), and its lower bound is the relaxation of the whole system with every
integer real (``solve_relaxed``), which no tied integer point can beat.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np

from planner import dec
from planner.constraints.errors import ConstraintConflictError, ConstraintError
from planner.constraints.system import ConstraintSet, EqualitySystem, compile_system
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.solve.factor import ConstrainedLeastSquares
from planner.solve.lattice import integer_least_squares
from planner.solve.relaxed import solve_relaxed
from planner.solve.tolerances import CONFLICT_TOL, PENALTY, PERIOD_RTOL, SOLVE_ATOL, TINY

MAX_S1_INTEGERS = 400
DEFAULT_S1_DEADLINE_S = 10.0  # seconds of integer search per form before "not proven"
NODE_CAP_WITHOUT_DEADLINE = 2_000_000  # enumeration nodes when deadline_s is None
COUPLED = "coupled rows (exact penalty)"  # stopped_by when dependent rows tie the integers


@dataclass(frozen=True)
class FormSolution:
    """The solved 1-form for one stripe pattern."""

    form: str
    sigma: np.ndarray  # (E,)
    k_faces: np.ndarray  # (F,) integers d1σ/P
    integers: dict[str, int]  # integer values by constraint label (incl. fixed ones)
    objective: float  # Σ w (σ − ω)²
    lower_bound: float  # the continuous relaxation's objective
    n_integers: int
    seconds: float
    max_residual: float  # max over rows of |Aσ + Ck − b|
    integrality_error: float  # max over faces of |d1σ − P k_faces|
    proven_optimal: bool
    nodes: int = 0  # enumeration nodes visited
    proven_lower_bound: float = 0.0  # no integer k does better (= objective when proven)
    stopped_by: str = ""  # why not proven: "deadline", "node cap", COUPLED; "" when proven
    search_seconds: float = 0.0  # lattice reduction and enumeration

    @property
    def gap(self) -> float:
        """objective − proven_lower_bound (0 when proven optimal)."""
        return max(self.objective - self.proven_lower_bound, 0.0)

    def proof_note(self) -> str:
        """One line for logs and report.json: proven, or why not and how far from proven."""
        if self.proven_optimal:
            return (f"S1 integers: proven optimal ({self.n_integers} integers, "
                    f"{self.nodes} nodes, {self.search_seconds:.2f} s)")
        if self.stopped_by == COUPLED:
            return (f"S1 integers: best found, not proven optimal: {COUPLED} "
                    f"({self.n_integers} integers)")
        return (f"S1 integers: best found, not proven optimal after {self.search_seconds:.1f} s "
                f"({self.stopped_by}; {self.n_integers} integers, {self.nodes} nodes, objective "
                f"{self.objective:.6g}, proven lower bound {self.proven_lower_bound:.6g}, gap "
                f"{self.gap:.3g})")


@dataclass(frozen=True)
class S1Solution:
    course: FormSolution
    wale: FormSolution
    course_system: EqualitySystem
    wale_system: EqualitySystem


@dataclass
class IntegerReduction:
    """``σ*(k) = σ0 + G k`` and ``J(k) = J0 + 2 gᵀk + kᵀHk`` for one system, target and
    factorisation; ``res0 + M k`` is the part of the rows no σ can satisfy."""

    sigma0: np.ndarray
    G: np.ndarray  # (E, K)
    res0: np.ndarray  # (R,)
    M: np.ndarray  # (R, K)
    H: np.ndarray
    g: np.ndarray
    J0: float
    coupled: bool = field(default=False)

    def objective(self, k: np.ndarray) -> float:
        k = np.asarray(k, dtype=float)
        return float(self.J0 + 2 * self.g @ k + k @ self.H @ k)


def reduce_to_integers(system: EqualitySystem, omega: np.ndarray, weights: np.ndarray,
                       factor: ConstrainedLeastSquares | None = None) -> IntegerReduction:
    """Eliminate σ (steps 1–2 of the module docstring)."""
    factor = factor or ConstrainedLeastSquares(system.A, weights)
    P = system.period
    atol = SOLVE_ATOL * P
    sigma0, res0 = factor.solve(omega, system.b, atol)
    K = system.n_integers
    # all K responses in one batched solve (the integer columns of C are sparse, few rows)
    G, M = factor.solve_columns(-system.C.toarray() if K else np.zeros((system.n_rows, 0)),
                                atol)
    d = sigma0 - omega
    WG = weights[:, None] * G
    coupled = bool(K and np.abs(M).max() > CONFLICT_TOL * P)
    return IntegerReduction(sigma0, G, res0, M, G.T @ WG, WG.T @ d, float(d @ (weights * d)),
                            coupled)


def _conflict(system: EqualitySystem, residual: np.ndarray) -> ConstraintConflictError:
    P = system.period
    order = np.argsort(-np.abs(residual))
    entries: list[str] = []
    for r in order:
        if abs(residual[r]) <= CONFLICT_TOL * P or len(entries) >= 6:
            break
        name = system.row_labels[r].split(":")[0]
        if name not in entries:
            entries.append(name)
    worst = float(np.abs(residual).max())
    return ConstraintConflictError(
        f"{system.form} constraints contradict each other: no 1-form satisfies all rows "
        f"(largest unreachable part {worst / P:.3g}·P, on "
        f"'{system.row_labels[order[0]]}'); the rows involved come from: "
        + "; ".join(entries) + ". Remove one of them or change its value", tuple(entries))


def solve_form(mesh: Mesh, omega: np.ndarray, weights: np.ndarray, system: EqualitySystem,
               period: float, *, progress: Progress = no_progress,
               deadline_s: float | None = DEFAULT_S1_DEADLINE_S) -> FormSolution:
    """Solve one form exactly (S1). ``period`` must be the period the system was compiled
    with (mesh units). ``deadline_s`` bounds the integer search (seconds; None: no limit but
    the node cap); past it the best point found is returned, not proven (module docstring).
    Raises ``ConstraintConflictError`` if the rows contradict each other."""
    t0 = time.perf_counter()
    if abs(period - system.period) > PERIOD_RTOL * max(abs(period), 1.0):
        raise ValueError(f"period {period} differs from the system's {system.period}")
    if deadline_s is not None and not (isinstance(deadline_s, int | float)
                                       and np.isfinite(deadline_s) and deadline_s > 0):
        raise ValueError(f"S1 deadline_s = {deadline_s!r}: give a positive number of seconds "
                         "(or None for no limit)")
    if system.n_integers > MAX_S1_INTEGERS:
        raise ConstraintError(f"{system.form}: {system.n_integers} integer unknowns is too many "
                              f"for the exact S1 search (at most {MAX_S1_INTEGERS}); fix "
                              "face indices or use an S2 strategy")
    omega = np.asarray(omega, dtype=float)
    weights = np.asarray(weights, dtype=float)
    P = system.period
    progress("solve", 0.0, f"{system.form}: factorising {system.n_rows} rows")
    factor = ConstrainedLeastSquares(system.A, weights)
    red = reduce_to_integers(system, omega, weights, factor)
    if not red.coupled and np.abs(red.res0).max(initial=0.0) > CONFLICT_TOL * P:
        raise _conflict(system, red.res0)
    H, g = red.H, red.g
    K = system.n_integers
    if red.coupled:
        rows = np.abs(red.M).max(axis=1) > CONFLICT_TOL * P
        Mr, nr = red.M[rows], red.res0[rows]
        lam = PENALTY * max(np.abs(np.diag(H)).max(initial=1.0), TINY) / max(
            np.abs(Mr).max() ** 2, TINY)
        H = H + lam * Mr.T @ Mr
        g = g + lam * Mr.T @ nr
    H = 0.5 * (H + H.T)
    k_hat = np.linalg.solve(H, -g) if K else np.zeros(0)
    # the continuous minimum bounds the integer one from below; with tied integers the
    # reduced problem's KKT point was no such bound (above the optimum in tests), so there
    # the relaxation of the whole system gives it (every integer real: a superset)
    lower = (red.objective(k_hat) if not red.coupled
             else solve_relaxed(system, omega, weights).objective)
    progress("solve", 0.5, f"{system.form}: integer search over {K} unknowns")
    # with a deadline the clock alone stops the search; without one, the node cap does
    ils = integer_least_squares(H, k_hat, deadline_s=deadline_s,
                                max_nodes=NODE_CAP_WITHOUT_DEADLINE if deadline_s is None
                                else sys.maxsize)
    k = ils.k
    sigma, res = factor.solve(omega, system.b - system.C @ k.astype(float), SOLVE_ATOL * P)
    if np.abs(res).max(initial=0.0) > CONFLICT_TOL * P:
        raise _conflict(system, res)
    Dk = dec.d1(mesh) @ sigma
    k_faces = np.rint(Dk / P).astype(np.int64)
    integers = dict(system.fixed)
    integers.update({lab: int(v) for lab, v in zip(system.integer_labels, k, strict=True)})
    d = sigma - omega
    seconds = time.perf_counter() - t0
    objective = float(d @ (weights * d))
    proven = bool(ils.complete and not red.coupled)
    if proven:
        bound = objective
    elif red.coupled:
        bound = float(lower)  # the penalised search bounds nothing about the tied problem
    else:
        bound = min(float(lower) + ils.lower_bound, objective)  # J(k) = J(k̂) + (k−k̂)ᵀH(k−k̂)
    sol = FormSolution(
        form=system.form, sigma=sigma, k_faces=k_faces, integers=integers,
        objective=objective, lower_bound=float(lower), n_integers=K,
        seconds=seconds, max_residual=float(np.abs(system.residual(sigma, k)).max(initial=0.0)),
        integrality_error=float(np.abs(Dk - P * k_faces).max(initial=0.0)),
        proven_optimal=proven, nodes=ils.nodes, proven_lower_bound=bound,
        stopped_by="" if proven else (COUPLED if red.coupled else ils.stopped_by),
        search_seconds=ils.seconds)
    progress("solve", 1.0, f"{system.form}: done in {seconds:.3f}s; {sol.proof_note()}")
    return sol


def solve_s1(mesh: Mesh, omega_c: np.ndarray, omega_w: np.ndarray,
             constraints: ConstraintSet, period_c: float, period_w: float, *,
             weights: np.ndarray | None = None, progress: Progress = no_progress,
             deadline_s: float | None = DEFAULT_S1_DEADLINE_S) -> S1Solution:
    """Compile and solve both forms (S1). ``weights`` default to ``dec.energy_weights``;
    ``deadline_s`` bounds each form's integer search (``solve_form``)."""
    w = dec.energy_weights(mesh) if weights is None else np.asarray(weights, dtype=float)
    sys_c = compile_system(mesh, constraints, "course", period_c)
    sys_w = compile_system(mesh, constraints, "wale", period_w)
    course = solve_form(mesh, omega_c, w, sys_c, period_c, progress=progress,
                        deadline_s=deadline_s)
    wale = solve_form(mesh, omega_w, w, sys_w, period_w, progress=progress,
                      deadline_s=deadline_s)
    return S1Solution(course, wale, sys_c, sys_w)
