"""S1 solve seconds on the shared meshes (targets: ≤ 0.1 s up to 1k faces, ≤ 2 s at 5.8k).

Each mesh: harmonic time from its first loop to the others (or to the vertex farthest from the
only loop), guidance forms, default constraints (boundary alignment + boundary-tight for
courses, wale closure for wales) plus two course placements, P_c and P_w = 1/20 of the height.
Prints V, F, E, integer count, median of 5 solve seconds (compile excluded; compile seconds
shown separately), objective and largest residual / P for each form.

    .venv/bin/python -m benchmarks.solve_s1 [../shared/meshes]

(from the repository root; ``python benchmarks/solve_s1.py`` works too.)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# Run as a script, benchmarks/ is first on sys.path and its planner.py shadows the planner
# package: put the repository root there instead (``python -m benchmarks.<name>`` needs none).
sys.path[:] = [str(ROOT)] + [p for p in sys.path if Path(p or ".").resolve() != ROOT / "benchmarks"]

from planner import dec  # noqa: E402
from planner.constraints import (  # noqa: E402
    ConstraintSet,
    StripePlacement,
    SurfacePoint,
    compile_system,
)
from planner.guidance import guidance_forms  # noqa: E402
from planner.mesh.load import load_mesh  # noqa: E402
from planner.solve import solve_form  # noqa: E402
from planner.timefunction import harmonic_time  # noqa: E402

# found in the folder given, by file name (the bundled folder holds the first four; the
# ../shared corpus all six, under generated/ and derived/)
MESHES = ["cylinder-27x10.obj", "curved-cylinder-9x6.obj", "hemisphere-7x32.obj",
          "misc-cactus.obj", "sock2-tri.obj", "bunny-open-base.obj"]


def setup(mesh):
    if len(mesh.loops) > 1:
        h = harmonic_time(mesh, [0], list(range(1, len(mesh.loops))))
    else:
        d = np.linalg.norm(mesh.vertices - mesh.loops[0].centroid, axis=1)
        h = harmonic_time(mesh, [0], end_vertex=int(np.argmax(d)))
    return guidance_forms(mesh, h)


def main(root: Path) -> None:
    print(f"{'mesh':<22} {'V':>5} {'F':>5} {'E':>5} | form    K  compile s  solve s (med 5)"
          "  objective   max res/P  proven")
    for name in MESHES:
        found = sorted(root.rglob(name))
        if not found:
            continue
        mesh = load_mesh(found[0])
        wc, ww = setup(mesh)
        w = dec.energy_weights(mesh)
        height = float(np.ptp(mesh.vertices[:, 2])) or 1.0
        faces = np.random.default_rng(0).choice(mesh.n_faces, 2, replace=False)
        cset = ConstraintSet(tuple(StripePlacement(SurfacePoint(int(f), (0.2, 0.3, 0.5)))
                                   for f in faces))
        for form, omega in (("course", wc), ("wale", ww)):
            P = height / 20
            t0 = time.perf_counter()
            system = compile_system(mesh, cset, form, P)
            t_compile = time.perf_counter() - t0
            times, sol = [], None
            for _ in range(5):
                t0 = time.perf_counter()
                sol = solve_form(mesh, omega, w, system, P)
                times.append(time.perf_counter() - t0)
            print(f"{Path(name).stem:<22} {mesh.n_vertices:>5} {mesh.n_faces:>5} "
                  f"{mesh.n_edges:>5} | {form:<6} {system.n_integers:>2}  {t_compile:9.4f}  "
                  f"{statistics.median(times):15.4f}  {sol.objective:9.4g}  "
                  f"{sol.max_residual / P:9.1e}  {sol.proven_optimal}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="?", type=Path, default=ROOT / "tests" / "data" / "meshes",
                    help="a folder holding the meshes named in MESHES (default: the bundled "
                         "tests/data/meshes; ../shared/meshes for the whole corpus)")
    main(ap.parse_args().meshes)
