"""S2, mixed-integer irregularity placement (paper §4.2), automated with helix elimination.

Problem: ``min Σ_e w_e (σ_e − ω_e)²`` s.t. ``A σ + C k = b`` (``planner.constraints``) with a
free integer stripe index on every face (user ``FaceIndex`` entries stay fixed), for the course
and the wale form, plus helix-elimination cycles ``∮_γ σ_c = 0`` found automatically.

Design of the many-integer solve (the paper used Gurobi, stopped early):

1. **Knöppel start** (``knoppel``): a complex phase ψ whose angle follows ω. Its stripe form is
   closed modulo P, so it yields an integer for every face at once, placed where the guidance
   field's curl accumulates (where a rounding of the continuous relaxation would smear it), and
   it already meets boundary alignment, tight boundaries and wale closure. The few other
   integers (boundary-tight paths, wale closure, user placements) are then solved exactly by
   S1 with the face integers fixed (``solve_form``), at every iteration.
1b. **Wale refinement** (``refine``, ``refine_rounds`` rounds, 0 to skip): the wale Knöppel
   phase is projected to |ψ| = 1 at every inverse-iteration step (``knoppel``), so its
   decreases follow the curl of ω_w over the height instead of crowding where it is dense;
   the refinement then moves single indices up to 3 face rings (or one unit of a ±2),
   cancels dipoles and adds or removes single indices, each scored exactly through the wale
   potential λ and columns of S⁻¹ and accepted one at a time while the energy falls. If the
   course loop meets a helix with no course singular ends (a wale that comes back to its
   row, which no course move can fix), the refinement is undone and the loop continues on
   the Knöppel wales.
1c. **Endless helices** (no course singular ends) that outlive the undo come from wale
   faces of |k_w| ≥ 2: at a period a fraction of the edge length (F = P / median edge ≤
   0.35) the Knöppel wales put several decreases in one face near a tip (sock at F = 0.25:
   −4 and −3 faces in the toe), whose interpolant bends wales back across the rows, so the
   tracer's decrease links run downwards. The wale indices are then split into single
   units on distinct free faces (``refine.spread_indices``, required, not scored against
   keeping them) and the course moves of the iteration go on. If such a helix still stalls
   the loop, the course pair nearest its wale path is cancelled (``_cancel_nearest``; rows
   re-route), or, with no course index within ``CLUSTER`` periods, the wale indices on and
   round its path move one face ring down in time (``refine.lower_units``: a decrease
   above the last row round a pole has no node to decrease into), and at the next such
   stall one ring up (a wale that runs over a protrusion tip, up one side and down the
   other, needs a decrease inside the last rows instead); down and up alternate.
2. **Continuous solve with all integers fixed**: the system matrix does not depend on the
   integers, so ``ConstrainedLeastSquares`` factorises it once per form and every integer
   assignment costs one refined back-solve.
3. **Helix loop** (course only; wales have no helices, §4.2): trace, find helices, build for each
   helix the cycle γ between its birth and death faces (``cycles``); by Stokes ``∮_γ σ_c = 0``
   is ``Σ_{f∈R} k_f = 0``. Candidate integer moves — cancel the ±1 pair, move the birth face
   to the death face's height (or the death face to the birth face's), or across γ — are
   scored exactly on that one factorisation (``_Mover``: ``Δσ = sP(z_b − z_a)`` with
   ``z_f = W⁻¹AᵀS⁻¹e_f``, which depends on no integer, so it is cached on the form for the
   whole run: one back-solve per face; the linear term ``W(σ−ω)·z_f = λ_f`` with
   ``λ = S⁻¹A(σ−ω)``, one back-solve per accepted move; all candidates scored at once),
   ordered by (cycles left unbalanced, [from iteration ``CANCEL_AFTER`` on, or 1 while more
   than ``CANCEL_MANY`` helices are left: cancellations first], energy);
   repair moves (from the ``REPAIR_SOURCES`` indices nearest the cycle's
   level) follow while a cycle is unbalanced, and if that fails a Knöppel restart on ω
   projected to ``∮_γ ω = 0`` is tried. Repeat until helix-free or ``max_iterations``. When a
   move and its repairs undo each other, or an iteration returns to a state met before, that
   helix's pair is cancelled first ("forced" in the log), so the loop cannot cycle.
   Cancelling first guarantees progress (each cancellation removes a short row) at the price
   of fewer short rows and a higher energy; the log shows each move. So that progress never
   hinges on the helix's two ends forming a ±1 pair (they are often the ends of two
   different pairs, possibly of one sign), cancelling either end with one of its
   ``CANCEL_NEAR`` nearest opposite indices is a candidate too. When an iteration brings no
   fewer helices than ``STALL`` iterations before ("stalled" in the log), cancellations come
   first and the ±1 pairs within ``CLUSTER`` periods of each helix's ends are cancelled too:
   the last helices otherwise walk through a cluster of pairs one pair per iteration.
   Also tried, as candidates scored by energy: an end moved *beside* the other end (same
   arc height, 1–4 periods along the row; ``BESIDE``), since a ±1 pair one above the other
   winds once whatever its offset. Measured: the energy seldom picks these.
4. **Re-insertion** (``restore``, at most ``restore_rounds`` traces, 0 to skip): once
   helix-free, the cancelled pairs (as they were, or with one end moved into the other's
   cell of the helix cycles) are re-inserted where they lower the energy, at least
   ``RESTORE_SPACING`` periods apart within one round, verified by a trace; the pairs nearest
   a helical try's helix ends are dropped and the rest tried again, and if no try is
   helix-free the helix-free state is kept. It never makes the result worse or helical.
   Measured (benchmark periods): bunny F=1 10 of 49 pairs back (course energy −36 %, wale
   edges within 10 %: 37 → 52 %), curved cylinder F=0.5 1 of 3 (−33 %), sock and bunny
   F=0.5 none; most energy-lowering re-insertions bring helices back.
5. **Proactive bands** (``bands``, ``band_width``, off by default): level-set band cycles
   balanced before the loop. Measured as no help (the bands docstring says why), kept as an
   option for experiments.

Reported: the objective (course + wale) and a lower bound per form, so the gap is visible:
the larger of the **continuous relaxation** (every integer real, helix cycles imposed as rows;
~0 here, since a free index on every face lets σ = ω) and the **region bound**
(``bound.multiscale_bound``: face rows summed over grid regions keep their integrality, the
coupling between regions dropped), both valid for every feasible point.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from planner.constraints import ConstraintSet, EqualitySystem, FaceIndex, compile_system
from planner.dec import energy_weights
from planner.errors import KnitStationError
from planner.knitgraph.check import CheckReport, check_knitgraph
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.s2.bands import BandLog, arc_height, balance_bands, band_cycles
from planner.s2.bound import multiscale_bound
from planner.s2.cycles import HelixCycle, face_time, helix_cycle
from planner.s2.knoppel import phase_course, phase_wale, stripe_form
from planner.s2.level_pairs import level_candidates
from planner.s2.refine import (
    RefineLog,
    face_neighbours,
    lower_units,
    refine_indices,
    spread_indices,
)
from planner.s2.restore import RestoreLog, restore_pairs
from planner.solve import ConstrainedLeastSquares, solve_form
from planner.solve.relaxed import fixed_rows
from planner.text import plural
from planner.trace import TraceResult, trace_knitgraph, wale_levels

NEAREST = 8  # candidate faces per move kind
CANCEL_AFTER = 2  # from this iteration on, cancelling a helix's ±1 pair comes first
CANCEL_MANY = 20  # ... and from iteration 1 on while more helices than this are left
REPAIRS = 4  # repair moves per helix for cycles left unbalanced
REPAIR_SOURCES = 8  # indices per side of an unbalanced cycle a repair may move
BESIDE = (1.0, 4.0)  # periods from the other end that a side-by-side move may go
CANCEL_NEAR = 4  # nearest opposite indices a helix end may be cancelled with
LEVEL_ROUNDS = 3  # traces spent verifying level pairs (``level_pairs``)
RESTORE_SPACING = 4.0  # periods kept between the pairs re-inserted in one restore round
CLUSTER = 3.0  # periods about a stalled helix's ends within which its pairs are cancelled
STALL = 1  # iterations without fewer helices after which cancellations come first (forced)


class S2Error(KnitStationError):
    """S2 cannot run on this input (says what is missing)."""

    exit_code = 3


@dataclass
class IterationLog:
    iteration: int
    helices: int
    course_singular: int
    wale_singular: int
    nodes: int
    objective: float
    seconds: float
    actions: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class S2Result:
    sigma_c: np.ndarray
    sigma_w: np.ndarray
    k_c: np.ndarray  # (F,) course stripe indices
    k_w: np.ndarray  # (F,) wale stripe indices
    trace: TraceResult
    check: CheckReport
    log: list[IterationLog]
    cycles: list[HelixCycle]
    objective_c: float
    objective_w: float
    lower_bound_c: float
    lower_bound_w: float
    n_integers: int
    helices_before: int
    helices_after: int
    seconds: float
    max_residual: float
    course_system: EqualitySystem
    wale_system: EqualitySystem
    wale_refine: RefineLog | None = None  # the local refinement of the wale indices
    bands: BandLog | None = None  # the proactive band balancing (``bands``), None if off
    restore: RestoreLog | None = None  # re-insertion of cancelled pairs (``restore``)

    @property
    def objective(self) -> float:
        return self.objective_c + self.objective_w

    @property
    def lower_bound(self) -> float:
        return self.lower_bound_c + self.lower_bound_w


class _Form:
    """One form's system, its factorisation and the integer bookkeeping."""

    def __init__(self, mesh: Mesh, system: EqualitySystem, omega: np.ndarray, w: np.ndarray):
        self.sys, self.omega, self.w = system, np.asarray(omega, float), w
        self.P = system.period
        self.factor = ConstrainedLeastSquares(system.A, w)
        self.col_of_face = np.full(mesh.n_faces, -1, dtype=np.int64)
        fc = np.nonzero(system.integer_faces >= 0)[0]
        self.col_of_face[system.integer_faces[fc]] = fc
        # z_f = W⁻¹AᵀS⁻¹e_f per face row (``_Mover``), cached for every mover of this form
        self.zcol: dict[int, int] = {}
        self.zstore = np.zeros((system.A.shape[1], 0))  # grown by doubling
        self.zrows = np.zeros(0, dtype=np.int64)  # the face row of each column
        self.zm = 0

    def load_columns(self, faces) -> None:
        need = sorted({int(f) for f in faces} - self.zcol.keys())
        if not need:
            return
        fac = self.factor
        rows = self.sys.integer_rows[self.col_of_face[need]]
        # one right side at a time: SuperLU's many-column solve was ~15× slower here
        Y = np.empty((fac.n_rows, len(need)))
        e = np.zeros(fac.n_rows)
        for n, r in enumerate(rows):
            e[r] = 1.0
            Y[:, n] = fac.lu.solve(e)
            e[r] = 0.0
        base, self.zm = self.zm, self.zm + len(need)
        if self.zm > self.zstore.shape[1]:
            grown = np.zeros((self.zstore.shape[0], max(self.zm, 2 * self.zstore.shape[1])))
            grown[:, :base] = self.zstore[:, :base]
            self.zstore = grown
        self.zstore[:, base:self.zm] = fac.winv[:, None] * (fac.AT @ Y)
        if self.zm > len(self.zrows):
            self.zrows = np.concatenate([self.zrows, np.zeros(self.zstore.shape[1]
                                                              - len(self.zrows), np.int64)])
        self.zrows[base:self.zm] = rows
        for n, f in enumerate(need):
            self.zcol[f] = base + n

    def integers_from(self, sigma: np.ndarray) -> np.ndarray:
        r = self.sys.integer_rows
        return np.rint((self.sys.A[r] @ sigma - self.sys.b[r]) / self.P).astype(np.int64)

    def faces(self, k: np.ndarray) -> np.ndarray:
        out = self.sys.face_index.copy()
        has = self.col_of_face >= 0
        out[has] = k[self.col_of_face[has]]
        return out

    def optimise_rest(self, mesh: Mesh, k: np.ndarray) -> np.ndarray:
        """k with the face integers kept and the few others (boundary-tight paths, wale
        closure, user placements) re-solved exactly by S1 (``planner.solve.solve_form``)."""
        faces = np.nonzero(self.sys.integer_faces >= 0)[0]
        if len(faces) == self.sys.n_integers:
            return k
        fixed = self.sys.fix_integers({int(c): int(k[c]) for c in faces})
        sol = solve_form(mesh, self.omega, self.w, fixed, self.P)
        out = k.copy()
        for c, lab in enumerate(self.sys.integer_labels):
            if self.sys.integer_faces[c] < 0:
                out[c] = sol.integers[lab]
        return out

    def solve(self, k: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(σ, objective, max residual) with every integer fixed to k."""
        rhs = self.sys.b - self.sys.C @ k.astype(float)
        sigma, res = self.factor.solve(self.omega, rhs, 1e-12 * self.P)
        d = sigma - self.omega
        return sigma, float(d @ (self.w * d)), float(np.abs(res).max(initial=0.0))


def _with_free_faces(cset: ConstraintSet, n_faces: int) -> ConstraintSet:
    given = {(c.face, c.form) for c in cset.entries if isinstance(c, FaceIndex)}
    free = tuple(FaceIndex(f, None, form, f"s2_index({form} face {f})")
                 for form in ("course", "wale") for f in range(n_faces)
                 if (f, form) not in given)
    return replace(cset, entries=tuple(cset.entries) + free)


def plan_s2(mesh: Mesh, omega_c: np.ndarray, omega_w: np.ndarray,
            constraints: ConstraintSet | None, period_c: float, period_w: float, *,
            time: np.ndarray | None = None, max_iterations: int = 15,
            weights: np.ndarray | None = None, start_course_indices: np.ndarray | None = None,
            refine_rounds: int = 8, band_width: float | None = None, restore_rounds: int = 6,
            progress: Progress = no_progress) -> S2Result:
    """Solve both forms with S2 and eliminate helices automatically (module docstring).

    ``time`` is the time function h (V,) the cycles follow; ``max_iterations`` bounds the
    trace / eliminate / re-solve loop (the log says whether it ended helix-free).
    ``start_course_indices`` (F,) replaces the Knöppel start of the course face indices (to
    start from a given, e.g. helical, placement). ``refine_rounds`` bounds the downhill
    refinement of the wale indices (``refine``; 0 keeps the Knöppel wales). ``band_width``
    (periods) spaces the proactive band cycles (``bands``; None: no bands, only the reactive
    helix cycles). ``restore_rounds`` bounds the traces spent re-inserting cancelled pairs once
    helix-free (``restore``; 0 to skip)."""
    if time is None:
        raise S2Error("S2 needs the time function h (time=...) to place helix-elimination "
                      "cycles along its isocontours")
    if not mesh.loops:
        raise S2Error("S2 needs a mesh with at least one boundary loop (a closed mesh has no "
                      "start course)")
    t0 = _time.perf_counter()
    cset = _with_free_faces(constraints or ConstraintSet(), mesh.n_faces)
    w = energy_weights(mesh) if weights is None else np.asarray(weights, dtype=float)
    progress("s2", 0.0, "compiling systems")
    course = _Form(mesh, compile_system(mesh, cset, "course", period_c), omega_c, w)
    wale = _Form(mesh, compile_system(mesh, cset, "wale", period_w), omega_w, w)
    progress("s2", 0.05, "Knöppel start")
    sc0, _ = stripe_form(mesh, omega_c, phase_course(mesh, omega_c, period_c,
                                                     cset.root_loop), period_c)
    sw0, _ = stripe_form(mesh, omega_w, phase_wale(mesh, omega_w, period_w), period_w)
    kc, kw = course.integers_from(sc0), wale.integers_from(sw0)
    if start_course_indices is not None:
        start = np.asarray(start_course_indices, dtype=np.int64)
        if start.shape != (mesh.n_faces,):
            raise S2Error(f"start_course_indices must hold one integer per face "
                          f"({mesh.n_faces}), got shape {start.shape}")
        has = course.col_of_face >= 0
        kc[course.col_of_face[has]] = start[has]
    kw = wale.optimise_rest(mesh, kw)
    kw_raw, refine_log, spread = kw, None, None
    wale_shifts = 0  # stalled endless helices met so far (even: wales down, odd: up)
    if refine_rounds:
        sigma_w, obj_w, _ = wale.solve(kw)
        wmover = _Mover(wale, kw, sigma_w, obj_w)
        movable = (wale.col_of_face >= 0) & (course.faces(kc) == 0)
        refine_log = refine_indices(wmover, movable, face_neighbours(mesh), refine_rounds)
        kw = wale.optimise_rest(mesh, wmover.k)
    sigma_w, obj_w, res_w = wale.solve(kw)
    kw_faces = wale.faces(kw)
    hf = face_time(mesh, time)
    centroid = mesh.vertices[mesh.faces].mean(axis=1)
    cycles: list[HelixCycle] = []
    band_log, band_notes, removed_bands = None, [], []
    if band_width is not None:
        progress("s2", 0.08, "balancing the band cycles")
        u = arc_height(mesh, omega_c, w, time)
        cycles = band_cycles(mesh, u, period_c, band_width)
        kc = course.optimise_rest(mesh, kc)
        sigma_c, obj_c, _ = course.solve(kc)
        bmover = _Mover(course, kc, sigma_c, obj_c)
        band_log = balance_bands(bmover, cycles, kw_faces == 0, centroid, face_time(mesh, u))
        kc, removed_bands = bmover.k, bmover.removed
        band_notes.append(
            f"bands: {band_log.bands} cycles, unbalanced {band_log.unbalanced_before} → "
            f"{band_log.unbalanced_after} by {band_log.moves} moves and "
            f"{band_log.cancellations} cancellations (energy {band_log.energy_before:.6g} → "
            f"{band_log.energy_after:.6g})")
    log: list[IterationLog] = []
    helices_before = -1
    visited = {course.faces(kc).tobytes()}
    levels = None  # wale levels, traced once per wale form
    beside = (face_time(mesh, arc_height(mesh, omega_c, w, time)), period_c)
    removed = list(removed_bands)  # pairs the loop cancelled (``restore`` tries them)

    def trace(kc):
        nonlocal levels
        kc = course.optimise_rest(mesh, kc)
        sigma_c, obj_c, res_c = course.solve(kc)
        if levels is None or levels.sigma_w is not sigma_w:
            levels = wale_levels(mesh, sigma_w, period_w, time)
            levels.sigma_w = sigma_w  # identity marks which σ_w these levels belong to
        tr = trace_knitgraph(mesh, sigma_c, sigma_w, period_c, period_w, time=time,
                             wale=levels)
        return kc, sigma_c, obj_c, res_c, tr, check_knitgraph(tr.graph, tr.row_ends)

    for it in range(max_iterations + 1):
        kc, sigma_c, obj_c, res_c, tr, rep = trace(kc)
        if helices_before < 0:
            helices_before = len(rep.helices)
        entry = IterationLog(it, len(rep.helices), len(tr.course_singular),
                             len(tr.wale_singular), tr.graph.n, obj_c + obj_w,
                             _time.perf_counter() - t0)
        if it == 0:
            entry.actions += band_notes
        log.append(entry)
        progress("s2", min(0.95, 0.1 + 0.85 * it / max(max_iterations, 1)),
                 f"iteration {it}: {len(rep.helices)} helices, {tr.graph.n} nodes")
        if not rep.helices or it == max_iterations:
            break
        endless = any(not h.birth_faces or not h.death_faces for h in rep.helices)
        if endless and refine_log is not None:
            # a helix with no course singular ends comes from the wales, which no course move
            # changes: undo the wale refinement (back to the Knöppel placement) and re-trace
            kw, refine_log = kw_raw, None
            sigma_w, obj_w, res_w = wale.solve(kw)
            kw_faces = wale.faces(kw)
            entry.actions.append("a helix has no course singular ends: wale refinement undone")
            continue
        if endless and spread is None:
            # still one (or the refinement was off): the Knöppel wales hold faces of |k_w| ≥ 2
            # where P is small against the faces, whose interpolant bends wales back across
            # the rows; split them into single units (``refine.spread_indices``)
            wmover = _Mover(wale, kw, sigma_w, obj_w)
            spread = spread_indices(wmover, (wale.col_of_face >= 0) & (course.faces(kc) == 0),
                                    face_neighbours(mesh))
            if spread:
                kw = wale.optimise_rest(mesh, wmover.k)
                sigma_w, obj_w, res_w = wale.solve(kw)
                kw_faces = wale.faces(kw)
                entry.actions.append(f"a helix has no course singular ends: {spread} wale "
                                     f"index units split off faces of |k_w| ≥ 2")
                # no re-trace first: the helices with course ends get their moves now too
        start_k, n_cycles = kc.copy(), len(cycles)
        stalled = it >= CANCEL_AFTER + STALL and entry.helices >= log[-1 - STALL].helices
        if endless and stalled:
            # an endless helix outlived the split: where no course index is near its wale
            # path, move the wale indices on and round the path one face ring down in time
            # (``refine.lower_units``; near course indices ``_cancel_nearest`` acts instead)
            up = wale_shifts % 2 == 1  # down first; up next (a wale over a tip needs an end)
            lowered = _lower_wales(mesh, wale, course, kc, kw, sigma_w, obj_w, tr,
                                   rep.helices, -hf if up else hf, centroid,
                                   CLUSTER * period_c)
            wale_shifts += 1
            if lowered is not None:
                kw, n_low = lowered
                sigma_w, obj_w, res_w = wale.solve(kw)
                kw_faces = wale.faces(kw)
                entry.actions.append(f"a helix with no course singular ends keeps coming "
                                     f"back, no course index near it: {n_low} wale index "
                                     f"units moved one ring {'up' if up else 'down'}")
        # many helices need cancellations early to be gone within max_iterations
        cancel_first = it >= CANCEL_AFTER or (it > 0 and entry.helices > CANCEL_MANY)
        if stalled:
            entry.actions.append(f"stalled: no fewer helices in {STALL} iterations, "
                                 "cancel pairs first")
        for force in ((True,) if stalled else (False, True)):
            # force: a state met before (the moves undid each other) is left by cancelling
            # the helices' pairs first, before keeping the cycles balanced
            mover = _Mover(course, start_k, sigma_c, obj_c)
            del cycles[n_cycles:]
            notes = ["forced: cancel pairs first (the moves led back to an earlier state)"
                     ] if force else []
            for h in rep.helices:
                if not h.birth_faces or not h.death_faces:
                    if stalled:
                        # it keeps coming back: the wale turns round near course short rows,
                        # so cancel the course pair nearest its wale path (rows re-route)
                        notes += _cancel_nearest(mover, tr.node_faces[
                            np.array(h.wale_path, dtype=np.int64).ravel()], centroid)
                    else:
                        notes.append(f"helix through rows {h.rows[:4]}: no singular ends, "
                                     "left as is")
                    continue
                cyc = helix_cycle(mesh, time, h.birth_faces[0], h.death_faces[0])
                if course.faces(mover.k)[[cyc.birth, cyc.death]].tolist().count(0):
                    continue  # an earlier move this iteration already took one of its ends
                before = mover.k.copy()
                notes += _eliminate(mover, kw_faces, cyc, cycles, hf, centroid,
                                    cancel_first, force, beside)
                if not force and np.array_equal(before, mover.k):
                    # the move and its repairs undid each other: cancel the pair instead
                    notes += _eliminate(mover, kw_faces, cyc, cycles, hf, centroid, True, True)
                if stalled:
                    notes += _cancel_cluster(mover, (cyc.birth, cyc.death), centroid,
                                             CLUSTER * period_c)
                if cyc.separates:
                    cycles.append(cyc)
            state = course.faces(mover.k).tobytes()
            if state not in visited:
                break
        visited.add(state)
        entry.actions += notes
        kc = mover.k
        removed += mover.removed
        if cycles and _balanced(course.faces(kc), cycles):
            # the greedy moves left a cycle unbalanced: try a global Knöppel restart whose
            # guidance respects the cycles
            restart = _knoppel_restart(mesh, course, cycles, cset.root_loop)
            kf_new, kf_old = course.faces(restart), course.faces(kc)
            _, e_new, _ = course.solve(restart)
            if (_balanced(kf_new, cycles), e_new) < (_balanced(kf_old, cycles), mover.energy):
                kc = restart
                entry.actions.append(f"Knöppel restart with {plural(len(cycles), 'cycle')} "
                                     f"balanced better (energy {e_new:.6g})")
    restore_log = None
    if restore_rounds and removed and not rep.helices:
        progress("s2", 0.96, f"re-inserting up to {len(removed)} cancelled pairs")
        state = {}

        def verify(k):
            out = trace(k)
            state["out"] = out
            entry = IterationLog(len(log), len(out[5].helices), len(out[4].course_singular),
                                 len(out[4].wale_singular), out[4].graph.n, out[2] + obj_w,
                                 _time.perf_counter() - t0)
            entry.actions.append(f"restore: {int(np.abs(course.faces(k)).sum())} course "
                                 f"singular faces after re-inserting cancelled pairs")
            log.append(entry)
            return {f for h in out[5].helices for f in h.birth_faces + h.death_faces}

        rmover = _Mover(course, kc, sigma_c, obj_c)
        held = [c for c in cycles if int(course.faces(kc)[c.region].sum()) == 0]
        restore_log = restore_pairs(rmover, removed, kw_faces == 0, verify, restore_rounds,
                                    held, centroid, spacing=RESTORE_SPACING * period_c)
        if restore_log.restored:
            kc, sigma_c, obj_c, res_c, tr, rep = state["out"]
            log[-1].actions.append(f"restore: kept {restore_log.restored} of "
                                   f"{restore_log.candidates} pairs (energy "
                                   f"{restore_log.energy_before:.6g} → "
                                   f"{restore_log.energy_after:.6g})")
        elif restore_log.rounds:
            log[-1].actions.append("restore: no helix-free re-insertion found, the last "
                                   "helix-free state is kept")
        # cancelled pairs offered level, ends side by side: short rows (``level_pairs``)
        lmover = _Mover(course, kc, sigma_c, obj_c)
        level = level_candidates(lmover, removed, beside[0], centroid, kw_faces == 0, period_c,
                                 held)
        level_log = restore_pairs(lmover, level, kw_faces == 0, verify, LEVEL_ROUNDS, held,
                                  centroid, near=0, spacing=RESTORE_SPACING * period_c)
        if level_log.restored:
            kc, sigma_c, obj_c, res_c, tr, rep = state["out"]
            log[-1].actions.append(f"level pairs: kept {level_log.restored} of {len(level)}")
    k_faces = course.faces(kc)
    cycles = [c for c in cycles if int(k_faces[c.region].sum()) == 0]  # those that hold
    lb_c = max(_lower_bound(course, cycles), multiscale_bound(mesh, course.sys, course.omega,
                                                              course.w))
    lb_w = max(_lower_bound(wale, []), multiscale_bound(mesh, wale.sys, wale.omega, wale.w))
    progress("s2", 1.0, f"{len(rep.helices)} helices left after {len(log) - 1} iterations")
    return S2Result(sigma_c, sigma_w, k_faces, kw_faces, tr, rep, log, cycles, obj_c, obj_w,
                    lb_c, lb_w, course.sys.n_integers + wale.sys.n_integers, helices_before,
                    len(rep.helices), _time.perf_counter() - t0, max(res_c, res_w),
                    course.sys, wale.sys, refine_log, band_log, restore_log)


def _balanced(k_faces: np.ndarray, cycles: list[HelixCycle]) -> int:
    """Total |Σ_R k| over the cycles' regions (0: every ∮_γ σ_c = 0 can hold)."""
    return int(sum(abs(int(k_faces[c.region].sum())) for c in cycles))


class _Mover:
    """Scores integer moves of one form on its one factorisation.

    Moving index s from face a to face b changes the face rows' right side by
    ``Δr = s P (e_b − e_a)``, so ``Δσ = s P (z_b − z_a)`` with ``z_f = W⁻¹Aᵀ S⁻¹ e_f`` (one
    back-solve per face, cached as a column of ``Z``) and the energy by
    ``2 W(σ−ω)·Δσ + Δσ·WΔσ``. The accepted state is re-solved with refinement at the next
    iteration."""

    def __init__(self, form: _Form, k: np.ndarray, sigma: np.ndarray, energy: float):
        self.c, self.k, self.sigma, self.energy = form, k.copy(), sigma.copy(), energy
        self.removed: list[dict[int, int]] = []  # pure removals (cancellations) applied
        self.col = form.zcol  # face → column of Z (the form's cache: z_f needs no state)
        self._potential()

    def _potential(self) -> None:
        """λ = S⁻¹A(σ−ω): then W(σ−ω)·z_f = λ[row f] (S symmetric), one back-solve per state
        instead of a product with every cached column."""
        fac = self.c.factor
        self.lam = fac.lu.solve(fac.A @ (self.sigma - self.c.omega))

    @property
    def m(self) -> int:
        return self.c.zm

    @property
    def Z(self) -> np.ndarray:
        return self.c.zstore[:, :self.c.zm]

    @property
    def gz(self) -> np.ndarray:
        """W(σ−ω)·z per cached column, for the current σ."""
        return self.lam[self.c.zrows[:self.c.zm]]

    @gz.setter
    def gz(self, value: np.ndarray) -> None:
        self._potential()  # callers set it after σ: recompute from σ itself

    def _load(self, faces) -> None:
        self.c.load_columns(faces)

    def cols(self, faces) -> np.ndarray:
        return np.array([self.col[int(f)] for f in faces], dtype=np.int64)

    def best(self, moves: list[tuple[str, dict[int, int]]], cycles: list[HelixCycle],
             prefer_cancel: bool = False, force: bool = False
             ) -> tuple[str, dict[int, int], int, float, tuple] | None:
        """The move with the fewest unbalanced cycles, then (with ``prefer_cancel``) a pair
        cancellation, then the lowest energy; with ``force`` a cancellation comes first."""
        if not moves:
            return None
        kf = self.c.faces(self.k)
        self._load({f for _, ch in moves for f in ch})
        n, width = len(moves), max(len(ch) for _, ch in moves)
        # moves padded to ``width`` faces (a padded slot changes nothing: dv = 0)
        face = np.zeros((n, width), dtype=np.int64)
        dv = np.zeros((n, width))
        for i, (_, ch) in enumerate(moves):
            for j, (f, v) in enumerate(ch.items()):
                face[i, j], dv[i, j] = f, v - int(kf[f])
        col = self.cols(face.ravel()).reshape(n, width)
        step = self.c.P * dv
        Z, lam = self.Z, self.lam[self.c.zrows[col]]
        d = sum(Z[:, col[:, j]] * step[:, j] for j in range(width))  # (E, n): Δσ per move
        e = (self.energy + 2.0 * (lam * step).sum(axis=1)
             + np.einsum("en,en->n", d, self.c.w[:, None] * d))
        if cycles:
            regions = np.array([c.region for c in cycles], dtype=np.int64)
            sums = regions @ kf
            new = sums[:, None] + sum(regions[:, face[:, j]] * dv[:, j].astype(np.int64)
                                      for j in range(width))
            unbalanced = np.abs(new).sum(axis=0)
        else:
            unbalanced = np.zeros(n, dtype=np.int64)
        first = np.array([0 if prefer_cancel and note.startswith("cancel") else 1
                          for note, _ in moves])
        keys = (e, unbalanced, first) if force else (e, first, unbalanced)
        i = int(np.lexsort(keys)[0])  # the last key is the primary one
        key = (keys[2][i], keys[1][i], e[i])
        return moves[i][0], moves[i][1], int(unbalanced[i]), float(e[i]), key

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, float]:
        return self.k.copy(), self.sigma.copy(), self.energy

    def restore(self, snap: tuple[np.ndarray, np.ndarray, float]) -> None:
        """Back to a ``snapshot`` (W(σ−ω)·z recomputed for every cached column)."""
        self.k, self.sigma, self.energy = snap[0].copy(), snap[1].copy(), snap[2]
        self._potential()

    def apply(self, change: dict[int, int], energy: float) -> None:
        kf = self.c.faces(self.k)
        fs = list(change)
        if all(v == 0 for v in change.values()):
            self.removed.append({f: int(kf[f]) for f in fs})
        dv = np.array([change[f] - int(kf[f]) for f in fs], dtype=float)
        d = self.Z[:, self.cols(fs)] @ (self.c.P * dv)
        for f in fs:
            self.k[self.c.col_of_face[f]] = change[f]
        self.sigma += d
        self._potential()  # keep W(σ−ω)·z_f current for the new σ
        self.energy = energy


def _cancel_cluster(mover: _Mover, ends: tuple[int, int], centroid: np.ndarray,
                    radius: float) -> list[str]:
    """Cancel the ±1 pairs within ``radius`` of a stalled helix's ends (nearest first): the
    helix that keeps coming back moves through such a cluster one pair per iteration."""
    form = mover.c
    kf = form.faces(mover.k)
    free = form.col_of_face >= 0
    near = np.zeros(len(kf), dtype=bool)
    for f in ends:
        near |= np.linalg.norm(centroid - centroid[f], axis=1) <= radius
    plus = np.nonzero(near & free & (kf > 0))[0]
    minus = np.nonzero(near & free & (kf < 0))[0]
    if not len(plus) or not len(minus):
        return []
    d = np.linalg.norm(centroid[plus][:, None] - centroid[minus][None, :], axis=2)
    notes = []
    while np.isfinite(d).any():
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        a, b = int(plus[i]), int(minus[j])
        d[i, :] = np.inf
        d[:, j] = np.inf
        change = {a: int(kf[a]) - 1, b: int(kf[b]) + 1}
        pick = mover.best([(f"stalled: cancel the pair at faces {a}, {b}", change)], [])
        mover.apply(change, pick[3])
        notes.append(f"{pick[0]} (energy {pick[3]:.6g})")
    return notes


def _lower_wales(mesh: Mesh, wale: _Form, course: _Form, kc: np.ndarray, kw: np.ndarray,
                 sigma_w: np.ndarray, obj_w: float, tr: TraceResult, helices: list,
                 hf: np.ndarray, centroid: np.ndarray, radius: float
                 ) -> tuple[np.ndarray, int] | None:
    """(new wale integers, units moved) for the endless helices with no course index within
    ``radius`` of their wale path, or None when none qualifies or nothing moved."""
    kcf = course.faces(kc)
    sing_c = np.nonzero(kcf != 0)[0]
    nbr = face_neighbours(mesh)
    sources: set[int] = set()
    for h in helices:
        if h.birth_faces and h.death_faces:
            continue
        faces = np.unique(tr.node_faces[np.array(h.wale_path, dtype=np.int64).ravel()])
        if len(sing_c) and np.linalg.norm(centroid[sing_c][:, None] - centroid[faces][None, :],
                                          axis=2).min() <= radius:
            continue
        ring = np.unique(nbr[faces].indices)
        sources.update(int(f) for f in ring)
    if not sources:
        return None
    wmover = _Mover(wale, kw, sigma_w, obj_w)
    moved = lower_units(wmover, np.array(sorted(sources)), kcf == 0, nbr, hf)
    return (wale.optimise_rest(mesh, wmover.k), moved) if moved else None


def _cancel_nearest(mover: _Mover, faces: np.ndarray, centroid: np.ndarray) -> list[str]:
    """Cancel the course index nearest ``faces`` (a helix's wale path) with the opposite
    index nearest to it: the fallback for a stalled helix with no course singular ends."""
    form = mover.c
    kf = form.faces(mover.k)
    free = form.col_of_face >= 0
    sing = np.nonzero(free & (kf != 0))[0]
    if not len(sing) or not len(faces):
        return ["helix with no singular ends: no course index left to cancel near it"]
    d = np.linalg.norm(centroid[sing][:, None] - centroid[faces][None, :], axis=2).min(axis=1)
    a = int(sing[np.argmin(d)])
    s = int(np.sign(kf[a]))
    opp = _nearest(np.nonzero(free & (kf * s < 0))[0], centroid, a, 1)
    if not len(opp):
        return [f"helix with no singular ends: no index opposite to face {a}"]
    b = int(opp[0])
    change = {a: int(kf[a]) - s, b: int(kf[b]) + s}
    pick = mover.best([(f"stalled, no singular ends: cancel the pair at faces {a}, {b}",
                        change)], [])
    mover.apply(change, pick[3])
    return [f"{pick[0]} (energy {pick[3]:.6g})"]


def _closest(faces: np.ndarray, hf: np.ndarray, level: float) -> np.ndarray:
    """The ``REPAIR_SOURCES`` faces nearest the cycle's level in h (the cheapest to move
    across it; scoring every index in the region made repairs cost most of an iteration)."""
    return faces[np.argsort(np.abs(hf[faces] - level), kind="stable")[:REPAIR_SOURCES]]


def _nearest(pool: np.ndarray, centroid: np.ndarray, src: int, n: int) -> np.ndarray:
    if not len(pool):
        return pool
    d = np.linalg.norm(centroid[pool] - centroid[src], axis=1)
    return pool[np.argsort(d)[:n]]


def _eliminate(mover: _Mover, kw_faces: np.ndarray, cyc: HelixCycle,
               cycles: list[HelixCycle], hf: np.ndarray, centroid: np.ndarray,
               prefer_cancel: bool, force: bool = False,
               beside: tuple[np.ndarray, float] | None = None) -> list[str]:
    """Best integer move for one helix, then repair moves for unbalanced cycles. ``beside``
    (face arc heights u, period) adds moves of an end to the other end's height *beside* it,
    ``BESIDE`` periods away along the row (a vertical ±1 pair winds once whatever its offset;
    side by side it makes a short row)."""
    course = mover.c
    kf = course.faces(mover.k)
    a, b = cyc.birth, cyc.death
    sa, sb = int(kf[a]), int(kf[b])
    movable = (course.col_of_face >= 0) & (kf == 0) & (kw_faces == 0)
    keep = cycles + ([cyc] if cyc.separates else [])
    moves: list[tuple[str, dict[int, int]]] = []
    if sa and sa == -sb and course.col_of_face[a] >= 0 and course.col_of_face[b] >= 0:
        moves.append((f"cancel the pair at faces {a}, {b}", {a: 0, b: 0}))
    if prefer_cancel or force:
        # an end with its nearest opposite index: a cancellation exists even when the
        # helix's ends have one sign (the loop's progress must not hinge on a ±1 pair)
        for src, s in ((a, sa), (b, sb)):
            if not s or course.col_of_face[src] < 0:
                continue
            opp = np.nonzero((kf * s < 0) & (course.col_of_face >= 0))[0]
            for g in _nearest(opp, centroid, src, CANCEL_NEAR):
                if int(g) not in (a, b):
                    moves.append((f"cancel the pair at faces {src}, {int(g)}",
                                  {src: int(kf[src]) - int(np.sign(s)),
                                   int(g): int(kf[g]) + int(np.sign(s))}))
    width = 0.5 * abs(hf[a] - hf[b]) + 1e-12
    for src, dst_h, s in ((a, hf[b], sa), (b, hf[a], sb)):
        if not s or course.col_of_face[src] < 0:
            continue
        near_h = np.nonzero(movable & (np.abs(hf - dst_h) <= 0.25 * width))[0]
        across = np.nonzero(movable & (cyc.region != cyc.region[src]))[0]
        for pool in (near_h, across):
            for f in _nearest(pool, centroid, src, NEAREST):
                moves.append((f"move the index {s:+d} from face {src} to face {int(f)}",
                              {src: 0, int(f): s}))
        if beside is not None:
            uf, P = beside
            dst = b if src == a else a
            d = np.linalg.norm(centroid - centroid[dst], axis=1)
            pool = np.nonzero(movable & (np.abs(uf - uf[dst]) <= 0.25 * P)
                              & (d >= BESIDE[0] * P) & (d <= BESIDE[1] * P))[0]
            pool = pool[np.argsort(d[pool])]
            for f in pool[np.linspace(0, len(pool) - 1, min(NEAREST, len(pool))).astype(int)]:
                moves.append((f"move the index {s:+d} from face {src} beside face {dst} "
                              f"to face {int(f)}", {src: 0, int(f): s}))
    notes = []
    pick = mover.best(moves, keep, prefer_cancel or force, force)
    if pick is None:
        return [f"helix between faces {a} and {b}: no integer move available"]
    mover.apply(pick[1], pick[3])
    notes.append(f"{pick[0]} (energy {pick[3]:.6g})")
    for _ in range(REPAIRS):
        kf = course.faces(mover.k)
        bad = [c for c in keep if int(kf[c.region].sum()) != 0]
        if not bad:
            break
        c = bad[0]
        s = int(np.sign(kf[c.region].sum()))
        movable = (course.col_of_face >= 0) & (kf == 0) & (kw_faces == 0)
        moves = []
        # move an index of the excess sign out of R, or one of the other sign into R
        for src in _closest(np.nonzero((kf == s) & c.region & (course.col_of_face >= 0))[0],
                            hf, c.level):
            for f in _nearest(np.nonzero(movable & ~c.region)[0], centroid, int(src), 4):
                moves.append((f"repair: move {s:+d} from face {int(src)} out to face {int(f)}",
                              {int(src): 0, int(f): s}))
        for src in _closest(np.nonzero((kf == -s) & ~c.region & (course.col_of_face >= 0))[0],
                            hf, c.level):
            for f in _nearest(np.nonzero(movable & c.region)[0], centroid, int(src), 4):
                moves.append((f"repair: move {-s:+d} from face {int(src)} in to face {int(f)}",
                              {int(src): 0, int(f): -s}))
        pick = mover.best(moves, keep)
        if pick is None or pick[2] >= _balanced(kf, keep):
            notes.append("repair: no move balances the cycles further")
            break
        mover.apply(pick[1], pick[3])
        notes.append(f"{pick[0]} (energy {pick[3]:.6g}, unbalanced cycles {pick[2]})")
    return notes


def _knoppel_restart(mesh: Mesh, course: _Form, cycles: list[HelixCycle], root_loop: int
                     ) -> np.ndarray:
    """Integers of a Knöppel phase for ω projected onto ``∮_γ ω = 0`` on every cycle (zero
    holonomy around each cycle, so the phase prefers not to wind there)."""
    n = mesh.n_edges
    A = sp.vstack([sp.csr_matrix((c.signs, (np.zeros(len(c.edges), dtype=np.int64), c.edges)),
                                 shape=(1, n)) for c in cycles]).tocsr()
    omega, _ = ConstrainedLeastSquares(A, course.w).solve(course.omega, np.zeros(len(cycles)))
    sigma, _ = stripe_form(mesh, omega, phase_course(mesh, omega, course.P, root_loop), course.P)
    k = course.integers_from(sigma)
    return k


def _lower_bound(form: _Form, cycles: list[HelixCycle]) -> float:
    """Continuous relaxation: every integer real, the helix cycles as rows ∮_γ σ = 0."""
    rows = fixed_rows(form.sys)
    blocks = [form.sys.A[rows]]
    rhs = [form.sys.b[rows]]
    n = form.sys.A.shape[1]
    for c in cycles:
        blocks.append(sp.csr_matrix((c.signs, (np.zeros(len(c.edges), dtype=np.int64),
                                               c.edges)), shape=(1, n)))
        rhs.append(np.zeros(1))
    A = sp.vstack(blocks).tocsr()
    if A.shape[0] == 0:
        return 0.0
    sigma, _ = ConstrainedLeastSquares(A, form.w).solve(form.omega, np.concatenate(rhs))
    d = sigma - form.omega
    return float(d @ (form.w * d))
