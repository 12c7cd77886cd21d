"""``plan``: mesh → time function → guidance → constraints → solve → exports → knit graph.

``plan_mesh(mesh, params, out_dir, progress)`` runs the stages in order, reports each on
``progress`` (stage name, fraction, message) and writes into ``out_dir``:

* ``forms.npz`` (``planner.export.forms``), ``report.json`` (``planner.export.report``),
  ``stripes.obj`` + ``stripes.mtl`` + ``stripes_texture.png`` and ``stripes.png``;
* when the later stages exist in this tree: ``knitgraph.txt`` and ``knitgraph.png`` (tracing,
  ``planner.trace``), the knittability check, and ``program.k`` (``planner.schedule``).

Conventions: lengths in millimetres (the mesh after ``scale``). ``course_height`` is the
spacing of knit-graph rows, the course period ``P_c``; ``wale_width`` the wale period ``P_w``
(the scheduler knits each graph node as two machine courses). The course texture is rooted on
the first start loop (α ≡ 0 there); boundary alignment σ_c|∂M = 0, boundary-tight paths from the
root loop to every other loop (∫ = P_c k + P_c/2) and wale closure (∮ σ_w = P_w k on all loops
but one) are added automatically. The objective of each form is ``Σ_e w_e (σ_e − ω_e)²`` with
the clamped cotan weights of ``planner.dec.energy_weights``.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from planner.dec import d1, energy_weights
from planner.errors import InputError, KnitStationError
from planner.export.forms import PlanForms, write_forms
from planner.export.report import FormReport, PlanReport, write_report
from planner.guidance import guidance_forms
from planner.mesh.load import load_mesh
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.timefunction import harmonic_time

STRATEGIES = ("s1", "s2")
INTEGRALITY_TOL = 1e-9  # |d1σ/P − k| allowed in forms.npz
CLOSURE_TOL = 1e-6  # edge mismatch of the integrated texture, in periods


class PlanError(KnitStationError):
    """The plan ran but its result cannot be used (not integral, not knittable)."""


@dataclass(frozen=True)
class PlanParams:
    """What ``knit-station plan`` takes besides the mesh and the output folder."""

    start: tuple[int, ...]
    end: tuple[int, ...] = ()
    end_vertex: int | None = None
    course_height: float = 4.0  # mm, = P_c
    wale_width: float = 4.0  # mm, = P_w
    constraints: str | None = None  # TOML constraints file
    scale: float = 1.0  # mesh units → mm
    strategy: str = "s1"
    profile: str | None = None  # machine profile TOML for scheduling (None: the default)
    render: bool = True  # write stripes.png / knitgraph.png
    knit: bool = True  # run trace, check and schedule when they exist

    def __post_init__(self) -> None:
        for key in ("course_height", "wale_width", "scale"):
            v = getattr(self, key)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise InputError(f"plan: {key.replace('_', '-')} = {v!r} must be a positive "
                                 "number (millimetres)" if key != "scale" else
                                 f"plan: scale = {v!r} must be a positive number")
        if self.strategy not in STRATEGIES:
            raise InputError(f"plan: unknown strategy {self.strategy!r} (use "
                             f"{' or '.join(STRATEGIES)})")


@dataclass
class PlanResult:
    out_dir: Path
    mesh: Mesh
    forms: PlanForms
    report: PlanReport
    artefacts: dict[str, Path] = field(default_factory=dict)
    trace: Any = None  # planner.trace.TraceResult when traced
    check: Any = None  # planner.knitgraph.check.CheckReport when checked
    program: Any = None  # the scheduled program when scheduled


def optional(module: str, attr: str) -> Any:
    """``module.attr`` if that module and name exist in this tree, else None (later stages are
    wired only when present). Errors inside an existing module propagate."""
    try:
        if importlib.util.find_spec(module) is None:
            return None
    except ModuleNotFoundError:
        return None
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and module.startswith(exc.name):
            return None
        raise
    return getattr(mod, attr, None)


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
    report = PlanReport(params=asdict(params))
    st = _Stages(report, progress)
    with st.stage("load", "reading the mesh"):
        if isinstance(mesh_or_path, Mesh):
            mesh, source = mesh_or_path, "<mesh>"
        else:
            mesh, source = load_mesh(mesh_or_path, scale=params.scale), str(mesh_or_path)
    report.mesh = {"path": source, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
                   "edges": mesh.n_edges, "loops": len(mesh.loops), "scale": params.scale}
    with st.stage("time", "harmonic time function"):
        h = harmonic_time(mesh, params.start, params.end, params.end_vertex)
    with st.stage("guidance", "guidance forms ω_c, ω_w"):
        omega_c, omega_w = guidance_forms(mesh, h)
        weights = energy_weights(mesh)
    with st.stage("constraints", "compiling constraints"):
        systems = _compile(mesh, params)
    solutions = {}
    for form, omega in (("course", omega_c), ("wale", omega_w)):
        with st.stage(f"solve {form}", f"{params.strategy.upper()} solve of σ_{form[0]}"):
            solutions[form] = _solve(mesh, systems[form], omega, weights, params, progress)
    forms = _forms(mesh, h, solutions, params)
    for form, sol in solutions.items():
        P = params.course_height if form == "course" else params.wale_width
        curl = d1(mesh) @ sol.sigma / P
        worst, row = _worst_row(systems[form], sol)
        report.forms[form] = FormReport(
            period=P, objective=sol.objective, integers=sol.n_integers,
            integer_values=dict(sol.integers),
            singular_faces=[int(f) for f in np.nonzero(getattr(forms, f"k_{form}"))[0]],
            max_residual=worst, max_residual_row=row,
            integrality=float(np.abs(curl - np.rint(curl)).max()) if len(curl) else 0.0,
            optimal=bool(sol.proven_optimal),
            solver={"seconds": sol.seconds, "lower_bound": sol.lower_bound,
                    "nodes": sol.nodes, "rows": systems[form].n_rows})
    result = PlanResult(out, mesh, forms, report)
    try:
        with st.stage("export", "forms.npz, stripes.obj, stripes.png"):
            _export(result, params)
        if params.knit:
            _knit_stages(result, params, st, progress)
    finally:
        report.artefacts = {k: p.name for k, p in result.artefacts.items()}
        write_report(out / "report.json", report)
        result.artefacts["report"] = out / "report.json"
    return result


def _compile(mesh: Mesh, params: PlanParams) -> dict[str, Any]:
    from planner.constraints.system import ConstraintSet, compile_system

    root = params.start[0]
    if params.constraints is not None:
        cset = _read_constraints(params.constraints, mesh, root)
    else:
        cset = ConstraintSet(root_loop=root)
    return {"course": compile_system(mesh, cset, "course", params.course_height),
            "wale": compile_system(mesh, cset, "wale", params.wale_width)}


def _read_constraints(path: str, mesh: Mesh, root: int) -> Any:
    read_constraints = optional("planner.constraints.tomlfile", "read_constraints")
    if read_constraints is None:
        raise InputError(f"{path}: constraints files are not supported by this build yet "
                         "(planner.constraints.tomlfile.read_constraints is missing)")
    return read_constraints(path, mesh, root_loop=root)


def _solve(mesh: Mesh, system: Any, omega: np.ndarray, weights: np.ndarray,
           params: PlanParams, progress: Progress) -> Any:
    """One form's ``planner.solve.FormSolution`` (S1 exact, or the S2 strategy)."""
    if params.strategy == "s2":
        solve_s2 = optional("planner.s2", "solve_form_s2")
        if solve_s2 is None:
            raise InputError("--strategy s2 is not available in this build (planner.s2 is "
                             "missing); use s1")
        return solve_s2(mesh, omega, weights, system, system.period, progress=progress)
    from planner.solve import solve_form

    return solve_form(mesh, omega, weights, system, system.period, progress=progress)


def _worst_row(system: Any, sol: Any) -> tuple[float, str]:
    """(largest |A σ + C k − b|, its row label)."""
    k = np.array([sol.integers[lab] for lab in system.integer_labels], dtype=float)
    r = np.abs(system.residual(sol.sigma, k))
    if len(r) == 0:
        return 0.0, ""
    i = int(np.argmax(r))
    return float(r[i]), system.row_labels[i]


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


def _knit_stages(result: PlanResult, params: PlanParams, st: _Stages, progress: Progress
                 ) -> None:
    """Trace → check → schedule, each only when its module exists in this tree."""
    report, out, forms = result.report, result.out_dir, result.forms
    trace_knitgraph = optional("planner.trace", "trace_knitgraph")
    if trace_knitgraph is None:
        report.skipped["trace"] = "planner.trace is not in this build"
        return
    from planner.knitgraph import write_knitgraph

    with st.stage("trace", "tracing level sets into a knit graph"):
        tr = trace_knitgraph(result.mesh, forms.sigma_course, forms.sigma_wale,
                             forms.period_course, forms.period_wale, forms.time, progress)
        result.trace = tr
        write_knitgraph(tr.graph, out / "knitgraph.txt")
        result.artefacts["knitgraph"] = out / "knitgraph.txt"
        report.extra["trace"] = {"nodes": tr.graph.n, "course_polylines": tr.course_polylines,
                                 "wale_polylines": tr.wale_polylines,
                                 "increases": tr.increases, "decreases": tr.decreases,
                                 "warnings": list(tr.warnings)}
        edge_stats = optional("planner.knitgraph.stats", "edge_stats")
        if edge_stats is not None:
            report.extra["edge_stats"] = _as_dict(edge_stats(tr.graph))
        else:
            report.skipped["edge_stats"] = "planner.knitgraph.stats is not in this build"
        write_knitgraph_png = optional("planner.knitgraph.render", "write_knitgraph_png")
        if params.render and write_knitgraph_png is not None:
            write_knitgraph_png(tr.graph, out / "knitgraph.png")
            result.artefacts["knitgraph_png"] = out / "knitgraph.png"
        elif params.render:
            report.skipped["knitgraph_png"] = "planner.knitgraph.render is not in this build"
    from planner.knitgraph.check import check_knitgraph

    with st.stage("check", "knittability and helices"):
        chk = check_knitgraph(tr.graph, tr.row_ends)
        result.check = chk
        report.extra["check"] = chk.to_dict()
    if not chk.ok:
        report.skipped["schedule"] = "the knit graph is not knittable"
        raise PlanError("the knit graph is not knittable: " + "; ".join(chk.lines(limit=5))
                        + " (see report.json; helices need level-set or helix-elimination "
                        "constraints, or --strategy s2)")
    schedule_knitgraph = optional("planner.schedule", "schedule_knitgraph")
    if schedule_knitgraph is None:
        report.skipped["schedule"] = "planner.schedule is not in this build"
        return
    from planner.profile import load_profile

    with st.stage("schedule", "scheduling onto the V-bed"):
        profile = load_profile(params.profile)
        sched = schedule_knitgraph(tr.graph, profile, out_path=out / "program.k",
                                   progress=progress)
        result.program = sched
        if (out / "program.k").is_file():
            result.artefacts["program"] = out / "program.k"


def _as_dict(x: Any) -> Any:
    if hasattr(x, "to_dict"):
        return x.to_dict()
    if hasattr(x, "__dataclass_fields__"):
        return asdict(x)
    return x
