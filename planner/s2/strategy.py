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
   the loop, the course pair nearest its wale path is cancelled (``moves.cancel_nearest``; rows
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
   scored exactly on that one factorisation (``mover.Mover``: ``Δσ = sP(z_b − z_a)`` with
   ``z_f = W⁻¹AᵀS⁻¹e_f``, which depends on no integer, so it is cached on the form for the
   whole run (``green.GreenCache``): one back-solve per face; the linear term
   ``W(σ−ω)·z_f = λ_f`` with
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

Modules: ``form`` (one form and its integers), ``green`` (its one factorisation and the cached
columns), ``mover`` (exact move scores), ``moves`` (the helix loop's move families),
``fallbacks`` (wale lowering, Knöppel restart), ``refine``, ``bands``, ``restore``, ``tracing``
(a course state solved and traced), ``result`` (the records), ``tolerances``.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from planner.constraints import ConstraintSet, compile_system
from planner.dec import energy_weights
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.s2.bands import BandLog, arc_height, balance_bands, band_cycles
from planner.s2.bound import multiscale_bound, relaxation_bound
from planner.s2.cycles import HelixCycle, face_time, helix_cycle
from planner.s2.fallbacks import knoppel_restart, lower_wales
from planner.s2.form import S2Form, with_free_faces
from planner.s2.knoppel import phase_course, phase_wale, stripe_form
from planner.s2.level_pairs import level_candidates
from planner.s2.mover import Mover
from planner.s2.moves import cancel_cluster, cancel_nearest, eliminate_helix, unbalanced
from planner.s2.refine import face_neighbours, refine_indices, spread_indices
from planner.s2.restore import RestoreLog, restore_pairs
from planner.s2.result import IterationLog, S2Error, S2Result
from planner.s2.tracing import CourseTracer, Traced
from planner.text import plural

__all__ = ["IterationLog", "S2Error", "S2Result", "plan_s2"]

CANCEL_AFTER = 2  # from this iteration on, cancelling a helix's ±1 pair comes first
CANCEL_MANY = 20  # ... and from iteration 1 on while more helices than this are left
LEVEL_ROUNDS = 3  # traces spent verifying level pairs (``level_pairs``)
RESTORE_SPACING = 4.0  # periods kept between the pairs re-inserted in one restore round
CLUSTER = 3.0  # periods about a stalled helix's ends within which its pairs are cancelled
STALL = 1  # iterations without fewer helices after which cancellations come first (forced)


@dataclass
class WaleState:
    """The wale integers and their fixed-integer solve (σ_w, energy, residual, face view)."""

    form: S2Form
    k: np.ndarray
    sigma: np.ndarray
    energy: float
    residual: float
    faces: np.ndarray

    @classmethod
    def solved(cls, form: S2Form, k: np.ndarray) -> WaleState:
        sigma, energy, residual = form.solve(k)
        return cls(form, k, sigma, energy, residual, form.faces(k))

    def mover(self) -> Mover:
        return Mover(self.form, self.k, self.sigma, self.energy)


@dataclass
class EndlessHelixWales:
    """The wale-side answers to a helix with no course singular ends (an endless helix: a
    wale that comes back to its row, which no course move can fix), in the order the loop
    tries them: undo the wale refinement (once), split wale indices of |k_w| ≥ 2 (once), and
    at every stall move the wales near it one face ring down, then up, alternately."""

    form: S2Form
    raw: np.ndarray  # the Knöppel wale integers, before the refinement
    refined: bool  # the refinement is in place (not undone yet)
    spread: int | None = None  # units split off faces of |k_w| ≥ 2 (None: not tried yet)
    shifts: int = 0  # stalls met so far (even: wales down next, odd: up)

    def undo_refinement(self, entry: IterationLog) -> WaleState:
        """Back to the Knöppel wales: the endless helix comes from the wales."""
        self.refined = False
        entry.actions.append("a helix has no course singular ends: wale refinement undone")
        return WaleState.solved(self.form, self.raw)

    def split(self, ctx: LoopContext, wale: WaleState, now: Traced, entry: IterationLog
              ) -> WaleState:
        """Still one (or the refinement was off): the Knöppel wales hold faces of |k_w| ≥ 2
        where P is small against the faces, whose interpolant bends wales back across the
        rows; split them into single units (``refine.spread_indices``)."""
        wmover = wale.mover()
        self.spread = spread_indices(wmover, self.form.free & (ctx.course.faces(now.k) == 0),
                                     face_neighbours(ctx.mesh))
        if not self.spread:
            return wale
        entry.actions.append(f"a helix has no course singular ends: {self.spread} wale "
                             f"index units split off faces of |k_w| ≥ 2")
        return WaleState.solved(self.form, self.form.optimise_rest(ctx.mesh, wmover.k))

    def shift(self, ctx: LoopContext, wale: WaleState, now: Traced, entry: IterationLog
              ) -> WaleState:
        """An endless helix outlived the split: where no course index is near its wale path,
        move the wale indices on and round the path one face ring down in time, at the next
        stall up (a wale over a tip needs an end) (``fallbacks.lower_wales``; near course
        indices ``moves.cancel_nearest`` acts instead)."""
        up = self.shifts % 2 == 1
        self.shifts += 1
        lowered = lower_wales(ctx.mesh, self.form, ctx.course, now.k, wale.k, wale.sigma,
                              wale.energy, now.trace, now.check.helices,
                              -ctx.hf if up else ctx.hf, ctx.centroid, CLUSTER * ctx.period_c)
        if lowered is None:
            return wale
        entry.actions.append(f"a helix with no course singular ends keeps coming back, no "
                             f"course index near it: {lowered[1]} wale index units moved one "
                             f"ring {'up' if up else 'down'}")
        return WaleState.solved(self.form, lowered[0])


@dataclass
class LoopContext:
    """What every helix-loop step reads and never changes."""

    mesh: Mesh
    course: S2Form
    time: np.ndarray
    hf: np.ndarray  # face time
    centroid: np.ndarray  # face centroids
    omega_c: np.ndarray
    weights: np.ndarray
    period_c: float
    root_loop: int

    @cached_property
    def beside(self) -> tuple[np.ndarray, float]:
        """(face arc heights u, course period) for ``moves.beside_moves``: one Laplace solve,
        made the first time a helix needs it (a helix-free start never does)."""
        u = arc_height(self.mesh, self.omega_c, self.weights, self.time)
        return face_time(self.mesh, u), self.period_c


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
    cset = with_free_faces(constraints or ConstraintSet(), mesh.n_faces)
    w = energy_weights(mesh) if weights is None else np.asarray(weights, dtype=float)
    progress("s2", 0.0, "compiling systems")
    course = S2Form(mesh, compile_system(mesh, cset, "course", period_c), omega_c, w)
    wale_form = S2Form(mesh, compile_system(mesh, cset, "wale", period_w), omega_w, w)
    progress("s2", 0.05, "Knöppel start")
    kc, kw = _knoppel_start(mesh, course, wale_form, cset.root_loop, start_course_indices)
    kw_raw, refine_log = kw, None
    if refine_rounds:
        wmover = WaleState.solved(wale_form, kw).mover()
        movable = wale_form.free & (course.faces(kc) == 0)
        refine_log = refine_indices(wmover, movable, face_neighbours(mesh), refine_rounds)
        kw = wale_form.optimise_rest(mesh, wmover.k)
    wale = WaleState.solved(wale_form, kw)
    ctx = LoopContext(mesh, course, time, face_time(mesh, time),
                      mesh.vertices[mesh.faces].mean(axis=1), course.omega, w, period_c,
                      cset.root_loop)
    cycles: list[HelixCycle] = []
    band_log, band_notes, removed = None, [], []  # removed: pairs cancelled (``restore``)
    if band_width is not None:
        progress("s2", 0.08, "balancing the band cycles")
        kc, cycles, band_log, removed = _balance_bands(ctx, omega_c, w, kc, wale, band_width)
        band_notes.append(
            f"bands: {band_log.bands} cycles, unbalanced {band_log.unbalanced_before} → "
            f"{band_log.unbalanced_after} by {band_log.moves} moves and "
            f"{band_log.cancellations} cancellations (energy {band_log.energy_before:.6g} → "
            f"{band_log.energy_after:.6g})")
    tracer = CourseTracer(mesh, course, period_w, time)
    log: list[IterationLog] = []
    visited = {course.faces(kc).tobytes()}
    walefix = EndlessHelixWales(wale_form, kw_raw, refine_log is not None)
    for it in range(max_iterations + 1):
        now = tracer(kc, wale.sigma)
        rep, tr = now.check, now.trace
        entry = _entry(it, now, wale.energy, t0)
        if it == 0:
            entry.actions += band_notes
        log.append(entry)
        progress("s2", min(0.95, 0.1 + 0.85 * it / max(max_iterations, 1)),
                 f"iteration {it}: {len(rep.helices)} helices, {tr.graph.n} nodes")
        if not rep.helices or it == max_iterations:
            break
        endless = any(not h.birth_faces or not h.death_faces for h in rep.helices)
        if endless and walefix.refined:
            wale, refine_log, kc = walefix.undo_refinement(entry), None, now.k
            continue  # re-trace on the Knöppel wales
        if endless and walefix.spread is None:
            wale = walefix.split(ctx, wale, now, entry)  # no re-trace: course moves follow
        n_cycles = len(cycles)
        stalled = it >= CANCEL_AFTER + STALL and entry.helices >= log[-1 - STALL].helices
        if endless and stalled:
            wale = walefix.shift(ctx, wale, now, entry)
        # many helices need cancellations early to be gone within max_iterations
        cancel_first = it >= CANCEL_AFTER or (it > 0 and entry.helices > CANCEL_MANY)
        if stalled:
            entry.actions.append(f"stalled: no fewer helices in {STALL} iterations, "
                                 "cancel pairs first")
        mover, notes = _course_moves(ctx, now, wale.faces, cycles, n_cycles, cancel_first,
                                     stalled, visited)
        visited.add(course.faces(mover.k).tobytes())
        entry.actions += notes
        kc = mover.k
        removed += mover.removed
        if cycles and unbalanced(course.faces(kc), cycles):
            kc = _try_restart(ctx, kc, mover.energy, cycles, entry)
    restore_log = None
    if restore_rounds and removed and not rep.helices:
        progress("s2", 0.96, f"re-inserting up to {len(removed)} cancelled pairs")
        restore_log, restored = _restore(ctx, tracer, now, wale, removed, cycles,
                                         restore_rounds, log, t0)
        if restored is not None:
            now, rep = restored, restored.check
    k_faces = course.faces(now.k)
    cycles = [c for c in cycles if int(k_faces[c.region].sum()) == 0]  # those that hold
    lb_c = max(relaxation_bound(course.sys, course.omega, course.w, cycles),
               multiscale_bound(mesh, course.sys, course.omega, course.w))
    lb_w = max(relaxation_bound(wale_form.sys, wale_form.omega, wale_form.w, []),
               multiscale_bound(mesh, wale_form.sys, wale_form.omega, wale_form.w))
    progress("s2", 1.0, f"{len(rep.helices)} helices left after {len(log) - 1} iterations")
    return S2Result(now.sigma, wale.sigma, k_faces, wale.faces, now.trace, rep, log, cycles,
                    now.objective, wale.energy, lb_c, lb_w,
                    course.sys.n_integers + wale_form.sys.n_integers, log[0].helices,
                    len(rep.helices), _time.perf_counter() - t0,
                    max(now.residual, wale.residual), course.sys, wale_form.sys, refine_log,
                    band_log, restore_log)


def _knoppel_start(mesh: Mesh, course: S2Form, wale: S2Form, root_loop: int,
                   start_course_indices: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(course, wale) integers of the Knöppel phases (the wale's non-face integers by S1);
    ``start_course_indices`` (F,) replace the course face indices."""
    sc0, _ = stripe_form(mesh, course.omega, phase_course(mesh, course.omega, course.P,
                                                          root_loop), course.P)
    sw0, _ = stripe_form(mesh, wale.omega, phase_wale(mesh, wale.omega, wale.P), wale.P)
    kc, kw = course.integers_from(sc0), wale.integers_from(sw0)
    if start_course_indices is not None:
        start = np.asarray(start_course_indices, dtype=np.int64)
        if start.shape != (mesh.n_faces,):
            raise S2Error(f"start_course_indices must hold one integer per face "
                          f"({mesh.n_faces}), got shape {start.shape}")
        kc = course.with_faces(kc, start)
    return kc, wale.optimise_rest(mesh, kw)


def _balance_bands(ctx: LoopContext, omega_c: np.ndarray, w: np.ndarray, kc: np.ndarray,
                   wale: WaleState, band_width: float
                   ) -> tuple[np.ndarray, list[HelixCycle], BandLog, list[dict[int, int]]]:
    """The proactive band cycles balanced (``bands``): (kc, cycles, log, pairs cancelled)."""
    mesh, course = ctx.mesh, ctx.course
    u = arc_height(mesh, omega_c, w, ctx.time)
    cycles = band_cycles(mesh, u, ctx.period_c, band_width)
    kc = course.optimise_rest(mesh, kc)
    sigma_c, obj_c, _ = course.solve(kc)
    bmover = Mover(course, kc, sigma_c, obj_c)
    band_log = balance_bands(bmover, cycles, wale.faces == 0, ctx.centroid, face_time(mesh, u))
    return bmover.k, cycles, band_log, list(bmover.removed)


def _entry(it: int, now: Traced, obj_w: float, t0: float) -> IterationLog:
    return IterationLog(it, len(now.check.helices), len(now.trace.course_singular),
                        len(now.trace.wale_singular), now.trace.graph.n, now.objective + obj_w,
                        _time.perf_counter() - t0)


def _course_moves(ctx: LoopContext, now: Traced, kw_faces: np.ndarray,
                  cycles: list[HelixCycle], n_cycles: int, cancel_first: bool, stalled: bool,
                  visited: set[bytes]) -> tuple[Mover, list[str]]:
    """One iteration's course moves for every helix of ``now`` (``cycles`` gains the cycles
    that separate). A state met before (the moves undid each other) is left by a second pass
    that cancels the helices' pairs first ("forced"); a stalled loop forces at once."""
    course = ctx.course
    for force in ((True,) if stalled else (False, True)):
        mover = Mover(course, now.k, now.sigma, now.objective)
        del cycles[n_cycles:]
        notes = ["forced: cancel pairs first (the moves led back to an earlier state)"
                 ] if force else []
        for h in now.check.helices:
            if not h.birth_faces or not h.death_faces:
                if stalled:
                    # it keeps coming back: the wale turns round near course short rows, so
                    # cancel the course pair nearest its wale path (rows re-route)
                    notes += cancel_nearest(mover, now.trace.node_faces[
                        np.array(h.wale_path, dtype=np.int64).ravel()], ctx.centroid)
                else:
                    notes.append(f"helix through rows {h.rows[:4]}: no singular ends, "
                                 "left as is")
                continue
            cyc = helix_cycle(ctx.mesh, ctx.time, h.birth_faces[0], h.death_faces[0])
            if course.faces(mover.k)[[cyc.birth, cyc.death]].tolist().count(0):
                continue  # an earlier move this iteration already took one of its ends
            before = mover.k.copy()
            notes += eliminate_helix(mover, kw_faces, cyc, cycles, ctx.hf, ctx.centroid,
                                     cancel_first, force, ctx.beside)
            if not force and np.array_equal(before, mover.k):
                # the move and its repairs undid each other: cancel the pair instead
                notes += eliminate_helix(mover, kw_faces, cyc, cycles, ctx.hf, ctx.centroid,
                                         True, True)
            if stalled:
                notes += cancel_cluster(mover, (cyc.birth, cyc.death), ctx.centroid,
                                        CLUSTER * ctx.period_c)
            if cyc.separates:
                cycles.append(cyc)
        if course.faces(mover.k).tobytes() not in visited:
            break
    return mover, notes


def _try_restart(ctx: LoopContext, kc: np.ndarray, energy: float, cycles: list[HelixCycle],
                 entry: IterationLog) -> np.ndarray:
    """The greedy moves left a cycle unbalanced: a global Knöppel restart whose guidance
    respects the cycles, kept if it balances them better (then by energy)."""
    course = ctx.course
    restart = knoppel_restart(ctx.mesh, course, cycles, ctx.root_loop)
    _, e_new, _ = course.solve(restart)
    if ((unbalanced(course.faces(restart), cycles), e_new)
            < (unbalanced(course.faces(kc), cycles), energy)):
        entry.actions.append(f"Knöppel restart with {plural(len(cycles), 'cycle')} "
                             f"balanced better (energy {e_new:.6g})")
        return restart
    return kc


class _RestoreTrial:
    """``restore_pairs``'s verification: trace a course state, log it, keep the last trace."""

    def __init__(self, tracer: CourseTracer, wale: WaleState, log: list[IterationLog],
                 t0: float):
        self.tracer, self.wale, self.log, self.t0 = tracer, wale, log, t0
        self.last: Traced | None = None

    def __call__(self, k: np.ndarray) -> set[int]:
        out = self.tracer(k, self.wale.sigma)
        self.last = out
        entry = _entry(len(self.log), out, self.wale.energy, self.t0)
        entry.actions.append(f"restore: {int(np.abs(self.tracer.course.faces(k)).sum())} "
                             "course singular faces after re-inserting cancelled pairs")
        self.log.append(entry)
        return out.helix_ends


def _restore(ctx: LoopContext, tracer: CourseTracer, now: Traced, wale: WaleState,
             removed: list[dict[int, int]], cycles: list[HelixCycle], rounds: int,
             log: list[IterationLog], t0: float) -> tuple[RestoreLog, Traced | None]:
    """Re-insert cancelled pairs once helix-free (``restore``), then offer them level
    (``level_pairs``): (the restore log, the accepted trace or None when the helix-free state
    is kept)."""
    course = ctx.course
    trial = _RestoreTrial(tracer, wale, log, t0)
    rmover = Mover(course, now.k, now.sigma, now.objective)
    held = [c for c in cycles if int(course.faces(now.k)[c.region].sum()) == 0]
    restore_log = restore_pairs(rmover, removed, wale.faces == 0, trial, rounds, held,
                                ctx.centroid, spacing=RESTORE_SPACING * ctx.period_c)
    kept = None
    if restore_log.restored:
        kept = trial.last
        log[-1].actions.append(f"restore: kept {restore_log.restored} of "
                               f"{restore_log.candidates} pairs (energy "
                               f"{restore_log.energy_before:.6g} → "
                               f"{restore_log.energy_after:.6g})")
    elif restore_log.rounds:
        log[-1].actions.append("restore: no helix-free re-insertion found, the last "
                               "helix-free state is kept")
    # cancelled pairs offered level, ends side by side: short rows (``level_pairs``)
    start = kept or now
    lmover = Mover(course, start.k, start.sigma, start.objective)
    level = level_candidates(lmover, removed, ctx.beside[0], ctx.centroid, wale.faces == 0,
                             ctx.period_c, held)
    level_log = restore_pairs(lmover, level, wale.faces == 0, trial, LEVEL_ROUNDS, held,
                              ctx.centroid, near=0, spacing=RESTORE_SPACING * ctx.period_c)
    if level_log.restored:
        kept = trial.last
        log[-1].actions.append(f"level pairs: kept {level_log.restored} of {len(level)}")
    return restore_log, kept
