"""S1 at scale: integers vs seconds vs proven on the benchmark cylinder with random placements.

The benchmark cylinder is ``planner.mesh.generate.cylinder(RINGS, AROUND, height=HEIGHT)``
(2592 faces, near-square faces), the course form from the harmonic time of loop 0 → loop 1 with
default constraints (boundary alignment, boundary-tight), P = height / 20, plus random stripe
placements (``StripePlacement`` on distinct random faces at random barycentric points, seeded)
until the course system has the requested number of integer unknowns. It is large enough that
400 placements never make rows dependent (on the bundled 27×10 cylinder, 200 already do, and the
exact-penalty path is then never proven). Each row: integers, median seconds of ``--repeat``
``solve_form`` calls (compile excluded), proven (every repeat), objective, the proven lower
bound and gap, enumeration nodes, and what stopped an unproven search.

    .venv/bin/python -m benchmarks.solve_s1_scale [--integers 6,11,...] [--deadline 10]
        [--repeat 3] [--json] [--base REF]

``--base REF`` runs this same workload on REF's planner (``benchmarks.base.run_at_ref``) and
prints both side by side. A base whose ``solve_form`` has no ``deadline_s`` has only its node
cap (2M nodes) and an LLL of unbounded time, so there each solve runs in a child process that
is stopped after the deadline plus ``--base-grace`` seconds (row ``stopped_by`` "timeout").
Timing on a machine shared with other work is pessimistic; compare the two sides of one run
(on a crowded machine set OPENBLAS_NUM_THREADS=1: threaded BLAS thrashes there, a 200 × 200 QR
took 0.7 s instead of 2 ms). "seconds" is the whole ``solve_form``; the deadline bounds only its
integer search (LLL + enumeration), the rest is the factorisation and the K responses.

Reach: the issue's target (200 integers proven in ≤ 2 s) is out of reach of exact enumeration on
this workload. The Gram matrix is dense and strongly coupled (normalised eigenvalues down to
1e-4, the smooth modes couple every placement), and the Gaussian-heuristic node count of a full
enumeration at the best radius found is ~3e9 at 81 integers, ~1e12 at 121 and ~5e17 at 200
(with a BKZ-20 basis from fpylll ~1e17 at 200); fplll's own C enumeration proves 81 in ~3 s and
not 121 within 100 s.
"""

from __future__ import annotations

import argparse
import inspect
import json
import multiprocessing as mp
import statistics
import sys
import time
from dataclasses import asdict, dataclass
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
from planner.mesh.generate import cylinder  # noqa: E402
from planner.solve import solve_form  # noqa: E402
from planner.timefunction import harmonic_time  # noqa: E402

INTEGERS = (6, 11, 21, 41, 81, 121, 200, 300, 400)
RINGS, AROUND, HEIGHT = 81, 36, 14.0
HAS_DEADLINE = "deadline_s" in inspect.signature(solve_form).parameters


@dataclass
class Case:
    mesh: object
    omega: np.ndarray
    weights: np.ndarray
    system: object
    period: float


@dataclass
class Row:
    integers: int
    seconds: float  # median over the repeats (deadline or timeout included)
    proven: bool  # every repeat proven optimal
    objective: float
    lower_bound: float  # proven lower bound on the integer optimum (None-like 0 at the base)
    gap: float
    nodes: int
    stopped_by: str


def cylinder_case(n_integers: int, seed: int = 0) -> Case:
    """The benchmark cylinder with ``n_integers`` course integers (module docstring)."""
    mesh = cylinder(RINGS, AROUND, radius=1.0, height=HEIGHT)
    h = harmonic_time(mesh, [0], [1])
    omega, _ = guidance_forms(mesh, h)
    P = HEIGHT / 20
    base = compile_system(mesh, ConstraintSet(), "course", P).n_integers
    count = n_integers - base
    if count < 0 or count > mesh.n_faces:
        raise SystemExit(f"solve_s1_scale: {n_integers} integers: the cylinder has {base} "
                         f"without placements and room for {mesh.n_faces} placements")
    rng = np.random.default_rng(seed)
    faces = rng.choice(mesh.n_faces, count, replace=False)
    bary = rng.dirichlet([2.0, 2.0, 2.0], size=count)  # away from the corners, never the centre
    cset = ConstraintSet(tuple(StripePlacement(SurfacePoint(int(f), tuple(float(x) for x in b)))
                               for f, b in zip(faces, bary, strict=True)))
    system = compile_system(mesh, cset, "course", P)
    return Case(mesh, omega, dec.energy_weights(mesh), system, P)


def _solve(case: Case, deadline: float):
    if HAS_DEADLINE:
        return solve_form(case.mesh, case.omega, case.weights, case.system, case.period,
                          deadline_s=deadline)
    return solve_form(case.mesh, case.omega, case.weights, case.system, case.period)


def _child(case: Case, deadline: float, queue) -> None:
    sol = _solve(case, deadline)
    queue.put((sol.objective, bool(sol.proven_optimal), int(getattr(sol, "nodes", 0))))


def solve_once(case: Case, deadline: float, grace: float) -> dict:
    """One timed solve: in this process when the planner has a deadline, else in a child
    process stopped at deadline + grace."""
    t0 = time.perf_counter()
    if HAS_DEADLINE:
        sol = _solve(case, deadline)
        return {"seconds": time.perf_counter() - t0, "proven": bool(sol.proven_optimal),
                "objective": sol.objective, "lower_bound": sol.proven_lower_bound,
                "gap": sol.gap, "nodes": sol.nodes, "stopped_by": sol.stopped_by}
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(case, deadline, queue))
    proc.start()
    proc.join(deadline + grace)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return {"seconds": time.perf_counter() - t0, "proven": False, "objective": float("nan"),
                "lower_bound": float("nan"), "gap": float("nan"), "nodes": 0,
                "stopped_by": "timeout"}
    objective, proven, nodes = queue.get(timeout=5)
    return {"seconds": time.perf_counter() - t0, "proven": proven, "objective": objective,
            "lower_bound": objective if proven else float("nan"),
            "gap": 0.0 if proven else float("nan"), "nodes": nodes,
            "stopped_by": "" if proven else "node cap"}


def measure(n_integers: int, repeat: int, deadline: float, grace: float) -> Row:
    case = cylinder_case(n_integers)
    runs = [solve_once(case, deadline, grace) for _ in range(repeat)]
    last = runs[-1]
    return Row(integers=case.system.n_integers,
               seconds=statistics.median(r["seconds"] for r in runs),
               proven=all(r["proven"] for r in runs), objective=last["objective"],
               lower_bound=last["lower_bound"], gap=last["gap"], nodes=last["nodes"],
               stopped_by=last["stopped_by"])


def print_table(rows: list[Row], deadline: float) -> None:
    print(f"S1 on cylinder({RINGS}, {AROUND}, height={HEIGHT}), deadline {deadline:g} s")
    print(f"{'integers':>8} {'seconds':>8} {'proven':>6} {'objective':>11} {'lower bnd':>11} "
          f"{'gap':>9} {'nodes':>9}  stopped by")
    for r in rows:
        print(f"{r.integers:>8} {r.seconds:8.3f} {str(r.proven):>6} {r.objective:11.6g} "
              f"{r.lower_bound:11.6g} {r.gap:9.3g} {r.nodes:>9}  {r.stopped_by}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--integers", default=",".join(map(str, INTEGERS)),
                    help="comma-separated integer counts (default %(default)s)")
    ap.add_argument("--deadline", type=float, default=10.0,
                    help="S1 deadline per solve, seconds (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="solves per row (median)")
    ap.add_argument("--base-grace", type=float, default=20.0,
                    help="a base without deadlines is stopped this long after the deadline")
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON array")
    ap.add_argument("--base", metavar="REF", help="also run on REF's planner, side by side")
    args = ap.parse_args(argv)
    counts = [int(t) for t in args.integers.split(",") if t.strip()]
    rows = []
    for n in counts:
        rows.append(measure(n, args.repeat, args.deadline, args.base_grace))
        print(f"solve_s1_scale: {n} integers done ({rows[-1].seconds:.2f} s)", file=sys.stderr)
    if args.json:
        print(json.dumps([asdict(r) for r in rows]))
        return
    print_table(rows, args.deadline)
    if args.base:
        from benchmarks.base import print_side_by_side, run_at_ref

        base_rows = run_at_ref(args.base, "solve_s1_scale",
                               ["--integers", args.integers, "--deadline", str(args.deadline),
                                "--repeat", str(args.repeat),
                                "--base-grace", str(args.base_grace)])
        print()
        print_side_by_side([asdict(r) for r in rows], base_rows, key="integers",
                           columns=["seconds", "proven", "objective", "nodes", "stopped_by"],
                           base_label=args.base)


if __name__ == "__main__":
    main()
