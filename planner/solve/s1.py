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

Rows the factorisation cannot satisfy for k = 0 while no integer column can change that are a
contradiction (``ConstraintConflictError`` naming the rows). When integer columns themselves are
tied by dependent rows (e.g. free face indices plus boundary alignment on every loop, Stokes),
the tie ``M k = −n₀`` is enforced by a large exact-penalty term; that case is solved but not
flagged ``proven_optimal``.
"""

from __future__ import annotations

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

CONFLICT_TOL = 1e-7  # × P: a row residual above this after refinement is a contradiction
MAX_S1_INTEGERS = 400
PENALTY = 1e8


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
    atol = 1e-13 * P
    sigma0, res0 = factor.solve(omega, system.b, atol)
    K = system.n_integers
    G = np.zeros((system.A.shape[1], K))
    M = np.zeros((system.n_rows, K))
    zero = np.zeros_like(sigma0)
    for j in range(K):
        col = -system.C[:, j].toarray().ravel()
        G[:, j], M[:, j] = factor.solve(zero, col, atol)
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
               period: float, *, progress: Progress = no_progress) -> FormSolution:
    """Solve one form exactly (S1). ``period`` must be the period the system was compiled
    with (mesh units). Raises ``ConstraintConflictError`` if the rows contradict each other."""
    t0 = time.perf_counter()
    if abs(period - system.period) > 1e-12 * max(abs(period), 1.0):
        raise ValueError(f"period {period} differs from the system's {system.period}")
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
        lam = PENALTY * max(np.abs(np.diag(H)).max(initial=1.0), 1e-300) / max(
            np.abs(Mr).max() ** 2, 1e-300)
        H = H + lam * Mr.T @ Mr
        g = g + lam * Mr.T @ nr
    H = 0.5 * (H + H.T)
    k_hat = np.linalg.solve(H, -g) if K else np.zeros(0)
    lower = red.objective(k_hat) if not red.coupled else _constrained_bound(red)
    progress("solve", 0.5, f"{system.form}: integer search over {K} unknowns")
    ils = integer_least_squares(H, k_hat)
    k = ils.k
    sigma, res = factor.solve(omega, system.b - system.C @ k.astype(float), 1e-13 * P)
    if np.abs(res).max(initial=0.0) > CONFLICT_TOL * P:
        raise _conflict(system, res)
    Dk = dec.d1(mesh) @ sigma
    k_faces = np.rint(Dk / P).astype(np.int64)
    integers = dict(system.fixed)
    integers.update({lab: int(v) for lab, v in zip(system.integer_labels, k, strict=True)})
    d = sigma - omega
    seconds = time.perf_counter() - t0
    progress("solve", 1.0, f"{system.form}: done in {seconds:.3f}s")
    return FormSolution(
        form=system.form, sigma=sigma, k_faces=k_faces, integers=integers,
        objective=float(d @ (weights * d)), lower_bound=float(lower), n_integers=K,
        seconds=seconds, max_residual=float(np.abs(system.residual(sigma, k)).max(initial=0.0)),
        integrality_error=float(np.abs(Dk - P * k_faces).max(initial=0.0)),
        proven_optimal=bool(ils.complete and not red.coupled), nodes=ils.nodes)


def _constrained_bound(red: IntegerReduction) -> float:
    """min J(k) over real k with the coupling rows ``res0 + M k = 0`` (dense KKT)."""
    rows = np.abs(red.M).max(axis=1) > 0
    M, n0 = red.M[rows], red.res0[rows]
    K = len(red.g)
    kkt = np.block([[red.H, M.T], [M, np.zeros((len(M), len(M)))]])
    sol = np.linalg.lstsq(kkt, np.r_[-red.g, -n0], rcond=None)[0]
    return red.objective(sol[:K])


def solve_s1(mesh: Mesh, omega_c: np.ndarray, omega_w: np.ndarray,
             constraints: ConstraintSet, period_c: float, period_w: float, *,
             weights: np.ndarray | None = None, progress: Progress = no_progress
             ) -> S1Solution:
    """Compile and solve both forms (S1). ``weights`` default to ``dec.energy_weights``."""
    w = dec.energy_weights(mesh) if weights is None else np.asarray(weights, dtype=float)
    sys_c = compile_system(mesh, constraints, "course", period_c)
    sys_w = compile_system(mesh, constraints, "wale", period_w)
    course = solve_form(mesh, omega_c, w, sys_c, period_c, progress=progress)
    wale = solve_form(mesh, omega_w, w, sys_w, period_w, progress=progress)
    return S1Solution(course, wale, sys_c, sys_w)
