"""``plan``: mesh → time function → guidance → constraints → solve → exports → knit graph.

``plan_mesh(mesh, params, out_dir, progress)`` runs the stages in order, reports each on
``progress`` (stage name, fraction, message) and writes into ``out_dir``:

* ``forms.npz`` (``planner.export.forms``), ``report.json`` (``planner.export.report``),
  ``stripes.obj`` + ``stripes.mtl`` + ``stripes_texture.png`` and ``stripes.png``;
* ``knitgraph.txt`` and ``knitgraph.png`` (tracing, ``planner.trace``; S2 traces as it
  iterates; then, unless ``relax=False``, nodes slide along their course rows for even
  stitch spacing where that does not lower the share of edges within 10 %,
  ``planner.trace.relax``, and those positions are written), the knittability
  check with edge-length statistics (``report.json`` ``extra.edge_stats`` of the written
  positions, ``extra.edge_stats_level_set`` of the raw traced ones, ``extra.relax`` the moves
  in units of P_w), and ``program.k`` (``planner.schedule``) when the graph is knittable and
  the program passes the virtual-bed check and the fidelity proof (stage ``verify``,
  ``report.json`` ``extra.verify``), then the peer check where its packages are installed
  (``extra.peer_check``; ``verify=False`` skips all three); ``knit=False`` stops after the
  forms.

Time function ``params.time`` (``planner.timefunction``): ``harmonic``, ``distance``, or
``auto`` (the default, ``planner.params.DEFAULT_TIME``): the harmonic plan is traced, relaxed
and measured, and where a share within 10 % is below ``AUTO_TIME_SHARE`` the distance plan
too; the more even is kept (``extra.time_auto``) and its trace and relaxation are the ones
written. Under ``auto`` even ``knit=False`` traces, to choose.

Solve: S1 (``planner.solve``) with the file's singular faces; S1 with ``auto_pair``
(``planner.s2.autopair.auto_pair_s1``: singular faces from S2 or Knöppel, paired on the Reeb
graph of h, joined by level sets, pairs in ``report.json`` ``extra.auto_pair``); or S2.

Conventions: lengths in millimetres (the mesh after ``scale``). ``course_height`` is the
spacing of knit-graph rows, the course period ``P_c``; ``wale_width`` the wale period ``P_w``.
The scheduler knits each graph node as two machine courses (``planner.schedule.scheduler``), so
one machine course is ``P_c / 2`` tall; ``report.json`` states both under ``"courses"``.
The course texture is rooted on the first start loop (α ≡ 0 there) unless the constraints file
sets ``[options] root_loop``; boundary alignment σ_c|∂M = 0, boundary-tight paths from the
root loop to every other loop (∫ = P_c k + P_c/2) and wale closure (∮ σ_w = P_w k on all loops
but one) are added automatically. The objective of each form is ``Σ_e w_e (σ_e − ω_e)²`` with
the clamped cotan weights of ``planner.dec.energy_weights``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.dec import d1, energy_weights
from planner.errors import KnitStationError
from planner.export.forms import PlanForms, write_forms
from planner.export.report import FormReport, PlanReport, write_report
from planner.guidance import guidance_forms
from planner.mesh.load import load_mesh
from planner.mesh.record import Mesh
from planner.params import (  # noqa: F401  (re-exported: the pipeline's public names)
    AUTO_TIME_SHARE,
    MACHINE_COURSES_PER_ROW,
    PAIR_SOURCES,
    STRATEGIES,
    PlanParams,
)
from planner.progress import Progress, no_progress
from planner.timefunction import time_function
from planner.tolerances import CLOSURE_TOL, INTEGRALITY_TOL

if TYPE_CHECKING:
    from planner.knitout.program import Program
    from planner.profile import MachineProfile


class PlanError(KnitStationError):
    """The plan ran but its result cannot be used (not integral, not knittable)."""


class NotKnittableError(PlanError):
    """The traced knit graph fails the knittability check (e.g. a helix). The cure lies in the
    user's choices (constraints, periods, strategy), so it exits like bad input."""

    exit_code = 3


@dataclass
class PlanResult:
    out_dir: Path
    mesh: Mesh
    forms: PlanForms
    report: PlanReport
    artefacts: dict[str, Path] = field(default_factory=dict)
    trace: Any = None  # planner.trace.TraceResult when traced
    relaxed: Any = None  # planner.trace.relax.RelaxedEmbedding when relaxed
    graph: Any = None  # the knit graph written (relaxed positions unless params.relax is off)
    check: Any = None  # planner.knitgraph.check.CheckReport when checked
    program: Any = None  # planner.schedule.ScheduleResult (.program) when scheduled


def _end_vertices(mesh: Mesh, params: PlanParams) -> list[int] | None:
    """The end vertices: the protrusion tips (``end_tips``), the given ones, or None (loops)."""
    if params.end_tips:
        from planner.ends import protrusion_tips

        return protrusion_tips(mesh, params.start)
    if params.end_vertices:
        return [int(v) for v in params.end_vertices]
    return None if params.end_vertex is None else [int(params.end_vertex)]


class _Stages:
    """Times each stage and reports its start and end on ``progress``."""

    def __init__(self, report: PlanReport, progress: Progress):
        self.report = report
        self.progress = progress

    @contextmanager
    def stage(self, name: str, message: str) -> Iterator[None]:
        self.progress(name, 0.0, message)
        t0 = time.perf_counter()
        try:
            yield
        except BaseException as exc:
            self.report.stages.append({"name": name, "seconds": time.perf_counter() - t0,
                                       "failed": f"{type(exc).__name__}: {exc}"})
            raise
        dt = time.perf_counter() - t0
        self.report.stages.append({"name": name, "seconds": dt})
        self.progress(name, 1.0, f"done in {dt:.3f} s")


def plan_mesh(mesh_or_path: Mesh | str | Path, params: PlanParams, out_dir: str | Path,
              progress: Progress = no_progress) -> PlanResult:
    """Run every planning stage and write the outputs into ``out_dir`` (created if needed).
    Raises ``InputError`` subclasses for bad input and ``PlanError`` for an unusable result;
    ``report.json`` is written whenever the solve finished, also when a later stage fails."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = PlanReport(params=asdict(params), courses=course_convention(params))
    st = _Stages(report, progress)
    with st.stage("load", "reading the mesh"):
        if isinstance(mesh_or_path, Mesh):
            mesh, source = mesh_or_path, "<mesh>"
        else:
            mesh, source = load_mesh(mesh_or_path, scale=params.scale), str(mesh_or_path)
    report.mesh = {"path": source, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
                   "edges": mesh.n_edges, "loops": len(mesh.loops), "scale": params.scale}
    if params.time == "auto":
        planned = _auto_time(mesh, params, st, report, progress)
    else:
        planned = _plan_forms(mesh, params, params.time, st, report, progress)
    forms, systems, solved, traced = (planned.forms, planned.systems, planned.solved,
                                      planned.traced)
    for form in ("course", "wale"):
        report.forms[form] = _form_report(mesh, systems[form], solved[form],
                                          getattr(forms, f"k_{form}"))
    result = PlanResult(out, mesh, forms, report)
    try:
        with st.stage("export", "forms.npz, stripes.obj, stripes.png"):
            _export(result, params)
        if params.knit:
            _knit_stages(result, params, st, progress, traced, planned.relaxed)
    finally:
        report.artefacts = {k: p.name for k, p in result.artefacts.items()}
        write_report(out / "report.json", report)
        result.artefacts["report"] = out / "report.json"
    return result


@dataclass
class _Planned:
    """The forms of one time function, before tracing (``traced`` where S2 traced already)."""

    forms: PlanForms  # forms.time is the time function
    systems: dict[str, Any]
    solved: dict[str, _Solved]
    traced: tuple[Any, Any] | None
    relaxed: Any = None  # planner.trace.relax result where --time auto relaxed it already


def _plan_forms(mesh: Mesh, params: PlanParams, kind: str, st: _Stages, report: PlanReport,
                progress: Progress) -> _Planned:
    """Time function ``kind`` → guidance → constraints → the solve of both forms."""
    with st.stage("time", f"{kind} time function"):
        ends = _end_vertices(mesh, params)
        h = time_function(mesh, params.start, params.end, ends, kind)
        if ends is not None:
            report.extra["end_vertices"] = {"vertices": list(ends),
                                            "source": "tips" if params.end_tips else "given"}
    with st.stage("guidance", "guidance forms ω_c, ω_w"):
        omega_c, omega_w = guidance_forms(mesh, h)
        weights = energy_weights(mesh)
    with st.stage("constraints", "reading and compiling constraints"):
        cset = _constraint_set(mesh, params)
        systems = {} if params.strategy == "s2" or params.auto_pair else _compile(mesh, cset,
                                                                                   params)
    traced = None
    solved: dict[str, _Solved] = {}
    if params.auto_pair:
        with st.stage("solve auto-pair", f"singular faces from {params.pair_source}, paired "
                      "on the Reeb graph of h, S1"):
            systems, solved, traced = _auto_pair(mesh, omega_c, omega_w, cset, h, params,
                                                 report, progress)
    elif params.strategy == "s1":
        from planner.solve import solve_form

        for form, omega in (("course", omega_c), ("wale", omega_w)):
            with st.stage(f"solve {form}", f"S1 solve of σ_{form[0]}"):
                sys_ = systems[form]
                sol = solve_form(mesh, omega, weights, sys_, sys_.period, progress=progress,
                                 deadline_s=params.s1_deadline)
                solved[form] = _solved_s1(sol)
    else:
        from planner.s2 import plan_s2

        with st.stage("solve s2", "S2: irregularity placement and helix elimination"):
            r = plan_s2(mesh, omega_c, omega_w, cset, params.course_height, params.wale_width,
                        time=h, weights=weights, progress=progress)
        systems = {"course": r.course_system, "wale": r.wale_system}
        solved = {"course": _Solved(r.sigma_c, r.objective_c, r.lower_bound_c, False, r.seconds),
                  "wale": _Solved(r.sigma_w, r.objective_w, r.lower_bound_w, False, r.seconds)}
        traced = (r.trace, r.check)
        report.extra["s2"] = {"iterations": [entry.to_dict() for entry in r.log],
                              "helices_before": r.helices_before,
                              "helices_after": r.helices_after, "cycles": len(r.cycles)}
    return _Planned(_forms(mesh, h, solved, params), systems, solved, traced)


def _auto_time(mesh: Mesh, params: PlanParams, st: _Stages, report: PlanReport,
               progress: Progress) -> _Planned:
    """``--time auto``: the harmonic plan, and where its course or wale share (relaxed
    positions, within 10 % of the target) is below ``AUTO_TIME_SHARE`` the distance plan too;
    the one whose smaller share is larger is kept (the harmonic one on a tie). What each gave
    goes to ``report.extra["time_auto"]``."""
    tried, best = [], None
    for kind in ("harmonic", "distance"):
        before = dict(report.extra)
        planned = _plan_forms(mesh, params, kind, st, report, progress)
        with st.stage("time auto", f"stitch evenness of the {kind} plan"):
            course, wale = _shares(mesh, planned, params, progress)
        tried.append({"time": kind, "course_within_10pct": course,
                      "wale_within_10pct": wale})
        extra = {k: v for k, v in report.extra.items() if before.get(k) is not v}
        if best is None or min(course, wale) > best[0]:
            best = (min(course, wale), kind, planned, extra)
        report.extra = before
        if min(course, wale) >= AUTO_TIME_SHARE:
            break
    _, kind, planned, extra = best
    report.extra.update(extra)
    report.extra["time_auto"] = {"chosen": kind, "tried": tried, "share": AUTO_TIME_SHARE}
    progress("time auto", 1.0, f"time function: {kind} (" + ", ".join(
        f"{t['time']} course {100 * t['course_within_10pct']:.1f} % / wale "
        f"{100 * t['wale_within_10pct']:.1f} %" for t in tried) + " within 10 %)")
    return planned


def _shares(mesh: Mesh, planned: _Planned, params: PlanParams,
            progress: Progress) -> tuple[float, float]:
    """Course and wale share within 10 % of the target, on the positions ``plan`` writes; the
    trace and relaxation made for it stay in ``planned`` (the later stages reuse them)."""
    from planner.knitgraph.stats import edge_stats
    from planner.trace import trace_knitgraph
    from planner.trace.relax import relax_rows

    f = planned.forms
    if planned.traced is None:  # S1: traced here and kept, so the trace stage need not repeat it
        from planner.knitgraph.check import check_knitgraph

        tr = trace_knitgraph(mesh, f.sigma_course, f.sigma_wale, f.period_course,
                             f.period_wale, f.time, progress)
        planned.traced = (tr, check_knitgraph(tr.graph, tr.row_ends))
    tr = planned.traced[0]
    graph = tr.graph
    if params.relax:
        planned.relaxed = relax_rows(mesh, tr, f.period_course, f.period_wale)
        graph = planned.relaxed.graph(tr.graph)
    stats = edge_stats(graph, f.period_course, f.period_wale)
    return stats.course.within, stats.wale.within


def course_convention(params: PlanParams) -> dict[str, float | int | str]:
    """What the periods mean on the machine (``report.json`` ``"courses"``)."""
    return {"course_period": params.course_height, "wale_period": params.wale_width,
            "machine_courses_per_row": MACHINE_COURSES_PER_ROW,
            "machine_course_height": params.course_height / MACHINE_COURSES_PER_ROW,
            "meaning": "course_period (--course-height) is the knit-graph row spacing; each "
                       f"row is knit as {MACHINE_COURSES_PER_ROW} machine courses"}


@dataclass
class _Solved:
    """One solved form, whichever strategy produced it."""

    sigma: np.ndarray
    objective: float
    lower_bound: float
    optimal: bool
    seconds: float
    nodes: int = 0
    proof: dict[str, Any] = field(default_factory=dict)  # S1: proven or why not (report.json)


def _solved_s1(fs: Any) -> _Solved:
    """An S1 ``FormSolution`` with its proof account: proven, or the best point found with
    the proven lower bound, the gap and why the search stopped."""
    proof = {"proven": bool(fs.proven_optimal), "stopped_by": fs.stopped_by,
             "proven_lower_bound": fs.proven_lower_bound, "gap": fs.gap,
             "search_seconds": fs.search_seconds, "note": fs.proof_note()}
    return _Solved(fs.sigma, fs.objective, fs.lower_bound, bool(fs.proven_optimal), fs.seconds,
                   fs.nodes, proof)


def _constraint_set(mesh: Mesh, params: PlanParams) -> Any:
    """The user's constraints (or none) with the automatic ones; the course texture is rooted
    on the first start loop unless the file's ``[options] root_loop`` says otherwise."""
    from planner.constraints import ConstraintSet, load_constraints

    root = params.start[0]
    if params.constraints is None:
        return ConstraintSet(root_loop=root)
    return load_constraints(params.constraints, mesh).rooted_at(root)


def _auto_pair(mesh: Mesh, omega_c: np.ndarray, omega_w: np.ndarray, cset: Any,
               h: np.ndarray, params: PlanParams, report: PlanReport, progress: Progress
               ) -> tuple[dict[str, Any], dict[str, _Solved], tuple[Any, Any]]:
    """``planner.s2.autopair.auto_pair_s1``; its pairs and level-set joins go to
    ``report.extra["auto_pair"]``, its trace and check are reused by the knit stages."""
    from planner.constraints import LevelSet
    from planner.s2.autopair import auto_pair_s1

    r = auto_pair_s1(mesh, omega_c, omega_w, cset, params.course_height, params.wale_width,
                     time=h, source=params.pair_source, progress=progress)
    sol = r.solution
    systems = {"course": sol.course_system, "wale": sol.wale_system}
    solved = {form: _solved_s1(fs) for form, fs in (("course", sol.course), ("wale", sol.wale))}
    added = r.constraints.entries[len(cset.entries):]  # auto_pair_s1 appends to the user's
    report.extra["auto_pair"] = {
        "source": r.source, "seconds": r.seconds,
        "pairs": [{"plus": a, "minus": b, "reeb_distance": d}
                  for (a, b), d in zip(r.pairs, r.reeb_distance, strict=True)],
        "level_sets": [{"label": c.label, "vertices": list(getattr(c.path, "vertices", ()))}
                       for c in added if isinstance(c, LevelSet)],
        "face_indices": len([c for c in added if not isinstance(c, LevelSet)]),
        "helix_joins": [list(j) for j in r.helix_joins],
        "source_helices": r.source_helices}
    return systems, solved, (r.trace, r.check)


def _compile(mesh: Mesh, cset: Any, params: PlanParams) -> dict[str, Any]:
    from planner.constraints import compile_system

    return {"course": compile_system(mesh, cset, "course", params.course_height),
            "wale": compile_system(mesh, cset, "wale", params.wale_width)}


def _form_report(mesh: Mesh, system: Any, sol: _Solved, k_faces: np.ndarray) -> FormReport:
    """Residuals of every row with the integers read back from σ (``a·σ − P k = b``)."""
    P = system.period
    rows = system.integer_rows
    k = np.rint((system.A[rows] @ sol.sigma - system.b[rows]) / P) if len(rows) else np.zeros(0)
    r = np.abs(system.residual(sol.sigma, k))
    worst = int(np.argmax(r)) if len(r) else 0
    faces = system.integer_faces
    values = {lab: int(v) for lab, v, f in zip(system.integer_labels, k, faces, strict=True)
              if f < 0 or v != 0}  # every path/loop integer; face integers only when non-zero
    curl = d1(mesh) @ sol.sigma / P
    return FormReport(
        period=P, objective=sol.objective, integers=system.n_integers, integer_values=values,
        singular_faces=[int(f) for f in np.nonzero(k_faces)[0]],
        max_residual=float(r[worst]) if len(r) else 0.0,
        max_residual_row=system.row_labels[worst] if len(r) else "",
        integrality=float(np.abs(curl - np.rint(curl)).max()) if len(curl) else 0.0,
        optimal=sol.optimal,
        solver={"seconds": sol.seconds, "lower_bound": sol.lower_bound, "nodes": sol.nodes,
                "rows": system.n_rows, **sol.proof})


def _forms(mesh: Mesh, h: np.ndarray, sol: dict[str, Any], params: PlanParams) -> PlanForms:
    D1 = d1(mesh)
    ks = {}
    for form, P in (("course", params.course_height), ("wale", params.wale_width)):
        curl = D1 @ sol[form].sigma / P
        k = np.rint(curl).astype(np.int64)
        worst = int(np.argmax(np.abs(curl - k))) if len(k) else 0
        if len(k) and abs(curl[worst] - k[worst]) > INTEGRALITY_TOL:
            raise PlanError(f"the {form} form is not integral: d1σ/P = {curl[worst]:.12g} on "
                            f"face {worst} (tolerance {INTEGRALITY_TOL:g})")
        ks[form] = k
    return PlanForms(mesh.vertices, mesh.faces, mesh.edges, sol["course"].sigma,
                     sol["wale"].sigma, float(params.course_height), float(params.wale_width),
                     h, ks["course"], ks["wale"])


def _root_vertex(mesh: Mesh, params: PlanParams) -> int:
    return int(mesh.loops[params.start[0]].vertices[0])


def _export(result: PlanResult, params: PlanParams) -> None:
    from planner.export.obj import write_stripes_obj
    from planner.export.render import write_stripes_png
    from planner.export.stripes import face_texture

    out, mesh, forms = result.out_dir, result.mesh, result.forms
    write_forms(out / "forms.npz", forms)
    result.artefacts["forms"] = out / "forms.npz"
    root = _root_vertex(mesh, params)
    course = face_texture(mesh, forms.sigma_course, forms.period_course, root)
    wale = face_texture(mesh, forms.sigma_wale, forms.period_wale, root)
    for form, tex in (("course", course), ("wale", wale)):
        result.report.forms[form].closure = tex.closure
    obj, mtl, tex = write_stripes_obj(out / "stripes.obj", mesh, course, wale)
    result.artefacts.update({"stripes_obj": obj, "stripes_mtl": mtl, "stripes_texture": tex})
    if params.render:
        write_stripes_png(out / "stripes.png", mesh, course, wale)
        result.artefacts["stripes_png"] = out / "stripes.png"
    for form, tex in (("course", course), ("wale", wale)):
        if tex.closure > CLOSURE_TOL:
            raise PlanError(f"the {form} form is not closed modulo its period: integrating "
                            f"around some loop misses a whole period by {tex.closure:.3g} P "
                            "(a boundary or handle loop lacks its constraint); see "
                            "stripes.png for the seam")


def _degenerate_hint(tr: Any, params: PlanParams, mesh: Mesh) -> str:
    """What to change when the traced graph is empty or a single course (one line)."""
    ends = params.end_tips or params.end_vertex is not None or bool(params.end_vertices)
    for form, lines in (("wale", tr.wale_polylines), ("course", tr.course_polylines)):
        if lines == 0:
            why = f"the {form} form has no level curve on the mesh"
            if params.strategy == "s1" and ends and not params.auto_pair:
                return (f"{why}: S1 places no singular face itself, and a mesh ending at a "
                        "vertex needs one at each tip (the wales meet there); use --auto-pair "
                        "or --strategy s2, or give the tips' face indices in --constraints")
            return f"{why}: give --constraints with its singular faces, or use --strategy s2"
    size = float(np.ptp(mesh.vertices, axis=0).max()) if mesh.n_vertices else 0.0
    return (f"the periods (--course-height {params.course_height:g}, --wale-width "
            f"{params.wale_width:g} mm) are too coarse for a mesh {size:.3g} mm across: "
            "choose smaller ones")


def _knit_stages(result: PlanResult, params: PlanParams, st: _Stages, progress: Progress,
                 traced: tuple[Any, Any] | None, relaxed: Any = None) -> None:
    """Trace (unless S2 already did) → check → schedule → ``program.k``; ``relaxed``: the
    relaxation of ``traced`` where ``--time auto`` made it to compare the time functions."""
    from planner.knitgraph import write_knitgraph
    from planner.knitgraph.check import check_knitgraph
    from planner.knitgraph.render import write_knitgraph_png
    from planner.knitgraph.stats import edge_stats
    from planner.trace import trace_knitgraph

    report, out, forms, mesh = result.report, result.out_dir, result.forms, result.mesh
    with st.stage("trace", "tracing level sets into a knit graph"):
        if traced is None:
            tr = trace_knitgraph(mesh, forms.sigma_course, forms.sigma_wale,
                                 forms.period_course, forms.period_wale, forms.time, progress)
        else:
            tr = traced[0]
        result.trace = tr
        report.extra["trace"] = {"nodes": tr.graph.n, "course_polylines": tr.course_polylines,
                                 "wale_polylines": tr.wale_polylines,
                                 "increases": tr.increases, "decreases": tr.decreases,
                                 "warnings": list(tr.warnings)}
        graph, faces = tr.graph, tr.node_faces
        if params.relax:  # inside the trace stage: the positions it writes are the relaxed ones
            from planner.trace.relax import relax_rows

            rel = relaxed if relaxed is not None and traced is not None else relax_rows(
                mesh, tr, forms.period_course, forms.period_wale)
            result.relaxed = rel
            graph, faces = rel.graph(tr.graph), rel.node_faces
            report.extra["relax"] = {"enabled": True, **rel.to_dict()}
        else:
            report.extra["relax"] = {"enabled": False}
        result.graph = graph
        write_knitgraph(graph, out / "knitgraph.txt")
        result.artefacts["knitgraph"] = out / "knitgraph.txt"
        report.extra["edge_stats"] = edge_stats(graph, forms.period_course,
                                                forms.period_wale).to_dict()
        report.extra["edge_stats_level_set"] = edge_stats(tr.graph, forms.period_course,
                                                          forms.period_wale).to_dict()
        if params.render:
            write_knitgraph_png(graph, out / "knitgraph.png", mesh=mesh, node_faces=faces)
            result.artefacts["knitgraph_png"] = out / "knitgraph.png"
    with st.stage("check", "knittability and helices"):
        chk = check_knitgraph(tr.graph, tr.row_ends) if traced is None else traced[1]
        result.check = chk
        report.extra["check"] = chk.to_dict()
    if not chk.ok:
        report.skipped["schedule"] = "the knit graph is not knittable"
        if chk.degenerate:
            raise NotKnittableError(f"the knit graph cannot be knitted: {chk.degenerate}; "
                                    + _degenerate_hint(tr, params, mesh))
        source_left = report.extra.get("auto_pair", {}).get("source_helices", 0)
        if params.auto_pair and source_left:
            hint = (f"the S2 solve that supplies the pairs ended with {source_left} helix(es) "
                    "itself, so no pairing of its faces holds: end elsewhere (--end-vertex V, "
                    "or --end loops), change --course-height/--wale-width, or use --pair-source "
                    "knoppel")
        elif params.auto_pair:
            hint = ("S1 with the auto-paired faces and the joins of each helical stripe's ends "
                    "still has helices: use --strategy s2 (it moves singular faces), another "
                    "--course-height/--wale-width, or --pair-source "
                    + ("knoppel" if params.pair_source == "s2" else "s2"))
        elif params.strategy == "s2":
            hint = ("S2 stopped with helices left: try a coarser --course-height/--wale-width, "
                    "another --end loop or vertex, or add helix-elimination constraints")
        else:
            hint = ("helices need level-set or helix-elimination constraints, --auto-pair, or "
                    "--strategy s2")
        if chk.dead_ends and not chk.helices:
            hint = ("the tracer could not move these decreases to a free stitch: try another "
                    "--course-height/--wale-width")
        raise NotKnittableError("the knit graph is not knittable: " + "; ".join(chk.lines(limit=5))
                        + f" (see report.json; {hint})")
    from planner.knitout import write_knitout
    from planner.profile import load_profile
    from planner.schedule import schedule_knitgraph

    profile = load_profile(params.profile)
    with st.stage("schedule", "scheduling onto the V-bed"):
        sched = schedule_knitgraph(graph, profile, progress=progress)
        report.extra["schedule"] = sched.figures()
    # no program is written that the virtual bed refuses or that does not knit the graph
    if not params.verify:
        report.extra["verify"] = {"skipped": "--no-verify"}
    else:
        _verify(st, report, sched.program, graph, profile, progress)
    write_knitout(sched.program, out / "program.k")
    result.program = sched
    result.artefacts["program"] = out / "program.k"
    if params.verify:
        _peer_stage(report, st, sched.program, profile)
    else:  # the peer is a verification too: --no-verify gives its seconds back as well
        report.skipped["peer_check"] = "--no-verify"


def _verify(st: _Stages, report: PlanReport, program: Any, graph: Any, profile: Any,
            progress: Progress) -> None:
    with st.stage("verify", "virtual-bed check and fidelity proof"):
        from planner.schedule.fidelity import check_program, prove_fidelity

        fabric = check_program(program, profile, source="program.k", progress=progress)
        proof = prove_fidelity(graph, program, profile, fabric=fabric,
                               source="program.k", progress=progress)
        report.extra["verify"] = {"loops": len(fabric.loops), "wale_links": proof.wale_links,
                                  "course_links": proof.course_links}


def _peer_stage(report: PlanReport, st: _Stages, program: Program,
                profile: MachineProfile) -> None:
    """The peer oracle's verdict on ``program.k`` (``planner.knitout.peer``) as
    ``extra.peer_check``, so an operator sees whether an independent machine model accepts it;
    skipped (and said so) where the peer packages are not installed."""
    from planner.knitout import knitout_text
    from planner.knitout.peer import peer_available, peer_check

    if not peer_available():
        report.skipped["peer_check"] = ("knitout-interpreter and virtual-knitting-machine are "
                                        "not installed (pip install -e '.[test]')")
        return
    with st.stage("peer_check", "second opinion: the peer machine model runs program.k"):
        verdict = peer_check(knitout_text(program), profile)
        report.extra["peer_check"] = verdict.report_dict()
