"""Programs a real SWG accepts (issue 11): every program the project writes, judged by the peer.

For each case the program is scheduled (a mesh is planned first, ``plan_mesh`` as ``plan``
does), checked on the project's virtual bed (``planner.knitout.bed``: the yarn-hook and
long-float rules included) and run through the peer oracle (``planner.knitout.peer``: the
knitout interpreter and virtual knitting machine, SWG091N2). Columns: nodes, our bed's verdict,
peer errors, peer warnings (of which about the hook or long floats), carriage passes,
transfers, yarns brought in, seconds to plan (meshes) or schedule (graphs), seconds of the peer.

Cases: the bundled meshes in ``tests/data/meshes`` (plan parameters in ``MESH_PLANS``), the
parametric garments (``planner.garments``, skipped with a note where that module is absent),
the knit graphs in ``tests/data`` (the author's and the project's planned graphs), the
generated graphs the scheduler tests use, and with ``--corpus`` the ``../shared`` meshes of
``benchmarks.knitgraph.MODELS`` at the median edge length (s2, as ``benchmarks.sweep``).
The dead-end and evenness columns belong to issue 11 part B.

Run: ``.venv/bin/python -m benchmarks.programs [--corpus] [--only NAME ...] [--finish waste]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import KnitStationError
from planner.knitgraph import read_knitgraph
from planner.knitgraph.graph import KnitGraph
from planner.knitout import knitout_text
from planner.knitout.bed import VirtualBed
from planner.knitout.peer import peer_check
from planner.knitout.program import Program
from planner.mesh.load import load_mesh
from planner.pipeline import PlanParams, plan_mesh
from planner.profile import MachineProfile
from planner.schedule import generators as gen
from planner.schedule import schedule_knitgraph

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"

#: bundled mesh -> plan parameters (periods in mm; the meshes are a few mm across)
MESH_PLANS: dict[str, PlanParams] = {
    "cylinder-27x10": PlanParams(start=(0,), end=(1,), course_height=0.5, wale_width=0.5,
                                 render=False),
    "curved-cylinder-9x6": PlanParams(start=(0,), end=(1,), course_height=0.5,
                                      wale_width=0.5, render=False),
    "hemisphere-7x32": PlanParams(start=(0,), end=(1,), course_height=0.11, wale_width=0.11,
                                  strategy="s2", render=False),
    "hemisphere-bff": PlanParams(start=(0,), end_tips=True, course_height=0.08,
                                 wale_width=0.08, strategy="s2", render=False),
    "misc-cactus": PlanParams(start=(0,), end=(1, 2), course_height=0.45, wale_width=0.45,
                              strategy="s2", render=False),
}

@dataclass
class Row:
    case: str
    nodes: int = 0
    bed: str = ""
    peer_errors: int = 0
    peer_warnings: int = 0
    hook_float: int = 0
    passes: int = 0
    transfers: int = 0
    yarns: int = 0
    seconds: float = 0.0
    peer_seconds: float = 0.0
    note: str = ""


def graph_cases() -> Iterator[tuple[str, Callable[[], KnitGraph]]]:
    for path in sorted((DATA / "knitgraphs").glob("*.txt")) + sorted(DATA.glob("schedule-*.txt")):
        yield path.stem, (lambda p=path: read_knitgraph(p))
    yield from ((f"gen-{name}", make) for name, make in gen.SAMPLES.items())


def judge(row: Row, program: Program, profile: MachineProfile) -> Row:
    try:
        VirtualBed(profile).run(program)
        row.bed = "ok"
    except KnitStationError as exc:
        row.bed = "refused"
        row.note = str(exc)[:120]
    t0 = time.perf_counter()
    verdict = peer_check(knitout_text(program), profile)
    row.peer_seconds = time.perf_counter() - t0
    row.peer_errors = len(verdict.errors)
    row.peer_warnings = len(verdict.warnings)
    row.hook_float = len(verdict.hook_or_float_warnings)
    if verdict.errors and not row.note:
        row.note = verdict.errors[0].text()[:120]
    return row


def run_graph(name: str, make: Callable[[], KnitGraph], profile: MachineProfile,
              finish: str) -> Row:
    g = make()
    row = Row(name, g.n)
    t0 = time.perf_counter()
    try:
        result = schedule_knitgraph(g, profile, finish=finish)
    except KnitStationError as exc:
        row.note = f"schedule: {exc}"[:120]
        return row
    row.seconds = time.perf_counter() - t0
    row.passes, row.transfers, row.yarns = result.passes, result.transfers, result.yarns
    return judge(row, result.program, profile)


def run_mesh(name: str, mesh: Path, params: PlanParams, profile: MachineProfile) -> Row:
    row = Row(name)
    with tempfile.TemporaryDirectory() as out:
        try:
            res = plan_mesh(mesh, params, out)
        except KnitStationError as exc:
            row.note = f"plan: {exc}"[:120]
            return row
        # the plan's own stages; its peer_check stage is timed in the peer column instead
        row.seconds = sum(s["seconds"] for s in res.report.stages if s["name"] != "peer_check")
    sched = res.program
    row.nodes = sched.nodes
    row.passes, row.transfers, row.yarns = sched.passes, sched.transfers, sched.yarns
    return judge(row, sched.program, profile)


def garment_cases(work: Path) -> Iterator[tuple[str, Path, PlanParams]]:
    """Each bundled garment at its default measurements, planned with the arguments
    ``knit-station garment NAME`` gives ``plan`` (S2, as ``benchmarks.garments``)."""
    garments = importlib.import_module("planner.garments")
    for name in garments.GARMENTS:
        g = garments.make_garment(name)
        path = work / f"{name}.obj"
        path.write_text(g.obj_text(), encoding="utf-8")
        a = g.plan_arguments(path)
        ends = {"end": tuple(a["end"])} if a["end"] else {"end_vertices": tuple(a["end_vertices"])}
        yield f"garment/{name}", path, PlanParams(
            start=tuple(a["start"]), **ends, course_height=a["course_height"],
            wale_width=a["wale_width"], strategy="s2", render=False)


def corpus_cases() -> Iterator[tuple[str, Path, PlanParams]]:
    from benchmarks.knitgraph import MODELS, SHARED, model_ends

    for name, rel, how in MODELS:
        path = SHARED / rel
        if not path.exists():
            continue
        mesh = load_mesh(path)
        start, end, vtx = model_ends(mesh, how)
        lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
        p = float(np.median(lengths))
        yield f"shared/{name}", path, PlanParams(
            start=tuple(start), end=tuple(end), end_vertices=tuple(vtx or ()),
            course_height=p, wale_width=p, strategy="s2", render=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", action="store_true", help="also the ../shared meshes")
    ap.add_argument("--only", nargs="*", help="case names to run (substring match)")
    ap.add_argument("--finish", default="bind-off", choices=("bind-off", "waste"))
    args = ap.parse_args()
    profile = MachineProfile()

    def wanted(name: str) -> bool:
        return not args.only or any(w in name for w in args.only)

    print(f"{'case':28} {'nodes':>6} {'bed':>7} {'p.err':>5} {'p.warn':>6} {'hook/fl':>7} "
          f"{'passes':>6} {'xfers':>6} {'yarns':>5} {'sec':>7} {'peer s':>6}  note")
    rows: list[Row] = []

    def show(row: Row) -> None:
        rows.append(row)
        print(f"{row.case:28} {row.nodes:6d} {row.bed:>7} {row.peer_errors:5d} "
              f"{row.peer_warnings:6d} {row.hook_float:7d} {row.passes:6d} {row.transfers:6d} "
              f"{row.yarns:5d} {row.seconds:7.2f} {row.peer_seconds:6.2f}  {row.note}",
              flush=True)

    for name, params in MESH_PLANS.items():
        if wanted(name):
            show(run_mesh(name, DATA / "meshes" / f"{name}.obj", params, profile))
    if importlib.util.find_spec("planner.garments") is None:
        print("(planner.garments is not on this branch: the bundled garments are skipped)")
    else:
        with tempfile.TemporaryDirectory() as work:
            for name, path, params in garment_cases(Path(work)):
                if wanted(name):
                    show(run_mesh(name, path, params, profile))
    for name, make in graph_cases():
        if wanted(name):
            show(run_graph(name, make, profile, args.finish))
    if args.corpus:
        for name, path, params in corpus_cases():
            if wanted(name):
                show(run_mesh(name, path, params, profile))
    bad = [r.case for r in rows if r.bed != "ok" or r.peer_errors or r.hook_float]
    print(f"\n{len(rows)} programs: {len(rows) - len(bad)} accepted by both the bed and the peer "
          f"with no hook or long-float warning" + (f"; not: {', '.join(bad)}" if bad else ""))


if __name__ == "__main__":
    main()
