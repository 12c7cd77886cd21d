"""Planner figures: S1 solve time and objective on the shared meshes, and a 100k-face plan.

    .venv/bin/python -m benchmarks.planner [--repeat 5] [--skip-big] [--big-faces 100000]

(from the repository root; ``python benchmarks/planner.py`` works too.)

Per mesh (``../shared/meshes``): V, F, integer unknowns (course + wale), the S1 solve time of
both forms (median of ``--repeat`` runs of ``planner.solve.solve_form``, compile excluded; the
compile time is listed separately) and the objectives Σ w(σ − ω)². Start at the lowest loop,
end at every other loop, or for a mesh with one opening at the vertex farthest from its rim.
Periods: bounding-box diagonal / 40 for both forms.

The big case plans a jittered tube (``planner.mesh.generate.cylinder``, radius 50 mm, height
200 mm, P = 4 mm) with ``planner.pipeline.plan_mesh`` end to end in a child process and reports
wall time, per-stage seconds and the child's peak RSS. Targets: S1 solve ≤ 0.1 s up to 1k faces,
≤ 2 s for the 5.8k-face bunny; the 100k-face plan ≤ 60 s and ≤ 4 GB.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# Run as a script, benchmarks/ is first on sys.path and its planner.py shadows the planner
# package: put the repository root there instead (``python -m benchmarks.<name>`` needs none).
sys.path[:] = [str(ROOT)] + [p for p in sys.path if Path(p or ".").resolve() != ROOT / "benchmarks"]

BUNDLED = ROOT / "tests" / "data" / "meshes"
SHARED_MESHES = ROOT.parent / "shared" / "meshes"  # the optional corpus, used when present
MESHES = {
    "cylinder": BUNDLED / "cylinder-27x10.obj",
    "curved cylinder": BUNDLED / "curved-cylinder-9x6.obj",
    "hemisphere": BUNDLED / "hemisphere-7x32.obj",
    "hemisphere-bff": BUNDLED / "hemisphere-bff.obj",
    "cactus": BUNDLED / "misc-cactus.obj",
    **({"sock2-tri": SHARED_MESHES / "derived" / "sock2-tri.obj",
        "bunny-open-base": SHARED_MESHES / "derived" / "bunny-open-base.obj"}
       if SHARED_MESHES.is_dir() else {}),
}


def ends(mesh) -> dict:
    loops = sorted(mesh.loops, key=lambda lp: lp.centroid[2])
    start = loops[0].id
    if len(loops) > 1:
        return {"start": (start,), "end": tuple(lp.id for lp in loops[1:])}
    from scipy.spatial import cKDTree

    gap, _ = cKDTree(mesh.vertices[loops[0].vertices]).query(mesh.vertices)
    far = int(np.argmax(gap))  # the vertex farthest from the opening
    return {"start": (start,), "end_vertex": far}


def bench_mesh(path: Path, repeat: int) -> dict:
    from planner.constraints import ConstraintSet, compile_system
    from planner.dec import energy_weights
    from planner.guidance import guidance_forms
    from planner.mesh.load import load_mesh
    from planner.solve import solve_form
    from planner.timefunction import harmonic_time

    mesh = load_mesh(path)
    e = ends(mesh)
    h = harmonic_time(mesh, e["start"], e.get("end", ()), e.get("end_vertex"))
    oc, ow = guidance_forms(mesh, h)
    w = energy_weights(mesh)
    P = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0))) / 40
    cset = ConstraintSet(root_loop=e["start"][0])
    t0 = time.perf_counter()
    systems = {f: compile_system(mesh, cset, f, P) for f in ("course", "wale")}
    compile_s = time.perf_counter() - t0
    times, sols = [], {}
    for _ in range(repeat):
        t0 = time.perf_counter()
        sols = {f: solve_form(mesh, om, w, systems[f], P) for f, om in (("course", oc),
                                                                         ("wale", ow))}
        times.append(time.perf_counter() - t0)
    return {"V": mesh.n_vertices, "F": mesh.n_faces, "loops": len(mesh.loops), "P": P,
            "integers": sum(s.n_integers for s in sols.values()),
            "solve_s": statistics.median(times), "compile_s": compile_s,
            "obj_course": sols["course"].objective, "obj_wale": sols["wale"].objective,
            "optimal": all(s.proven_optimal for s in sols.values()),
            "residual": max(s.max_residual / P for s in sols.values())}


def big_child(faces: int, out: str) -> None:
    from planner.mesh.generate import cylinder
    from planner.pipeline import PlanParams, plan_mesh

    around = 200
    rings = faces // (2 * around) + 1
    mesh = cylinder(rings, around, radius=50.0, height=200.0, jitter=0.3)
    t0 = time.perf_counter()
    err = ""
    try:
        plan_mesh(mesh, PlanParams(start=(0,), end=(1,), course_height=4.0, wale_width=4.0),
                  out)
    except Exception as exc:  # report the failing stage, keep the figures
        err = f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    rep = json.loads((Path(out) / "report.json").read_text()) if (
        Path(out) / "report.json").is_file() else {"stages": []}
    print(json.dumps({"F": mesh.n_faces, "V": mesh.n_vertices, "wall": wall, "error": err,
                      "stages": rep["stages"], "skipped": rep.get("skipped", {}),
                      "nodes": rep.get("extra", {}).get("trace", {}).get("nodes")}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-big", action="store_true")
    ap.add_argument("--big-faces", type=int, default=100_000)
    ap.add_argument("--big-child", metavar="DIR", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.big_child:
        big_child(args.big_faces, args.big_child)
        return
    print(f"{'mesh':<16} {'V':>5} {'F':>5} {'int':>3} {'solve s':>8} {'compile s':>9} "
          f"{'obj course':>11} {'obj wale':>10} optimal residual/P")
    for name, rel in MESHES.items():
        r = bench_mesh(rel, args.repeat)
        print(f"{name:<16} {r['V']:>5} {r['F']:>5} {r['integers']:>3} {r['solve_s']:>8.4f} "
              f"{r['compile_s']:>9.3f} {r['obj_course']:>11.5g} {r['obj_wale']:>10.5g} "
              f"{str(r['optimal']):>7} {r['residual']:.1e}")
    if args.skip_big:
        return
    with tempfile.TemporaryDirectory() as d:
        proc = subprocess.run([sys.executable, "-m", "benchmarks.planner", "--big-child", d,
                               "--big-faces", str(args.big_faces)], capture_output=True,
                              text=True, cwd=ROOT)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # KiB → MiB
    if proc.returncode:
        print(proc.stderr)
        return
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    stages = ", ".join(f"{s['name']} {s['seconds']:.2f}" + (" FAILED" if "failed" in s else "")
                       for s in r["stages"])
    print(f"\nbig tube: V {r['V']}, F {r['F']}: plan {r['wall']:.1f} s wall "
          f"(target ≤ 60 s), peak RSS {rss:.0f} MiB (target ≤ 4096)")
    print(f"  stages: {stages}")
    if r["nodes"] is not None:
        print(f"  knit graph: {r['nodes']} nodes")
    if r["skipped"]:
        print("  skipped: " + "; ".join(f"{k}: {v}" for k, v in r["skipped"].items()))
    if r["error"]:
        print(f"  stopped: {r['error']}")


if __name__ == "__main__":
    main()
