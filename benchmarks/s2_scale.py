"""S2 against mesh size: CPU seconds per stage on a tube of 1k … 100k faces, growth exponents.

    .venv/bin/python -m benchmarks.s2_scale [--sizes 1000 4000 16000 64000 100000]
        [--repeat 3] [--json] [--base [REF]]

The mesh is the jittered tube of ``benchmarks.planner``'s big case (``planner.mesh.generate
.cylinder``, radius 50 mm, height 200 mm, jitter 0.3, P = 4 mm for both forms, start at loop 0,
end at loop 1), with ``around`` and ``rings`` chosen so its quads stay near square at every
size (around ≈ √(F/2 · 2π·50/200)); the period is fixed, so the knit graph keeps its ~4000
nodes and only the mesh resolution grows. Stages, each timed in CPU seconds
(``time.process_time``, all threads of this process; on a shared machine wall time would
mostly measure the neighbours): ``time`` (``harmonic_time``), ``guidance``
(``guidance_forms`` + ``energy_weights``), ``s2`` (``planner.s2.plan_s2`` with its defaults,
its own helix-loop traces included), ``trace`` (``trace_knitgraph`` of the final forms, as
``plan``'s trace stage) and ``check`` (``check_knitgraph``). Each figure is the median of
``--repeat`` runs. The exponent column is ``log(t_i / t_{i−1}) / log(F_i / F_{i−1})`` of the
S2 stage between consecutive sizes (1: linear). ``--base REF`` (default ``main``) runs the same
script on REF's planner in the same run (``benchmarks.base.run_at_ref``), side by side.

Measured (two runs, each with ``--base main`` side by side, 2 cores shared with six other
jobs: pessimistic, and CPU seconds still vary with the load, e.g. main at 64k 33.3 s in the
first run and 11.4 s in the second). S2 CPU seconds now | main, run 1 (``--repeat 3``, main at
bb88327): 1k 0.11 | 0.15, 4k 0.28 | 1.42, 16k 1.63 | 9.82, 64k 4.79 | 33.3, 100k 8.41 | 73.9;
run 2 (``--repeat 1``, main at 8504055): 1k 0.12 | 0.17, 4k 0.27 | 0.59, 16k 1.43 | 2.71,
64k 5.13 | 11.4, 100k 8.98 | 20.6. Exponent 16k → 64k: 0.77 and 0.92 (main 0.88 and 1.03;
the issue measured 1.3 on main); 64k → 100k: 1.26 and 1.25 (main 1.78 and 1.32). The
tube is helix-free from the Knöppel start at every size, so the helix loop does not run here;
what grows faster than F are the four sparse factorisations (the two Knöppel phases, the two
forms' S: ~F^1.5 on a 2-D mesh), about half of S2 at 100k faces (1.5 s CPU per Knöppel
factorisation, 0.47 s per S, plus the wale phase's inverse iterations); the rest is linear
(compiling the systems, the trace, the bound).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:] = [str(ROOT)] + [p for p in sys.path if Path(p or ".").resolve() != ROOT / "benchmarks"]

STAGES = ("time", "guidance", "s2", "trace", "check")
PERIOD = 4.0  # mm, both forms (benchmarks.planner's big case)


def tube(faces: int):
    """The jittered tube of about ``faces`` faces (module docstring)."""
    from planner.mesh.generate import cylinder

    around = max(8, int(round((faces / 2 * 2 * np.pi * 50.0 / 200.0) ** 0.5)))
    rings = max(2, int(round(faces / (2 * around)))) + 1
    return cylinder(rings, around, radius=50.0, height=200.0, jitter=0.3)


def run_once(mesh) -> tuple[dict[str, float], dict]:
    from planner.constraints import ConstraintSet
    from planner.dec import energy_weights
    from planner.guidance import guidance_forms
    from planner.knitgraph.check import check_knitgraph
    from planner.s2 import plan_s2
    from planner.timefunction import harmonic_time
    from planner.trace import trace_knitgraph

    sec: dict[str, float] = {}
    t = time.process_time()
    h = harmonic_time(mesh, (0,), (1,), None)
    sec["time"] = time.process_time() - t
    t = time.process_time()
    oc, ow = guidance_forms(mesh, h)
    w = energy_weights(mesh)
    sec["guidance"] = time.process_time() - t
    t = time.process_time()
    res = plan_s2(mesh, oc, ow, ConstraintSet(root_loop=0), PERIOD, PERIOD, time=h, weights=w)
    sec["s2"] = time.process_time() - t
    t = time.process_time()
    tr = trace_knitgraph(mesh, res.sigma_c, res.sigma_w, PERIOD, PERIOD, time=h)
    sec["trace"] = time.process_time() - t
    t = time.process_time()
    chk = check_knitgraph(tr.graph, tr.row_ends)
    sec["check"] = time.process_time() - t
    return sec, {"helices": len(chk.helices), "nodes": int(tr.graph.n),
                 "objective": float(res.objective), "iterations": len(res.log) - 1}


def run(sizes: list[int], repeat: int) -> list[dict]:
    rows = []
    for n in sizes:
        mesh = tube(n)
        runs = [run_once(mesh) for _ in range(repeat)]
        row = {"faces": int(mesh.n_faces), "target": n, **runs[-1][1]}
        for s in STAGES:
            row[f"{s}_s"] = statistics.median(r[0][s] for r in runs)
        rows.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    for prev, row in zip(rows, rows[1:], strict=False):
        row["s2_exponent"] = (math.log(row["s2_s"] / prev["s2_s"])
                              / math.log(row["faces"] / prev["faces"]))
    return rows


def _print(rows: list[dict], label: str) -> None:
    print(f"{label}: CPU seconds (time.process_time), median of the runs")
    print(f"{'faces':>7} " + " ".join(f"{s:>9}" for s in STAGES)
          + f" {'exp s2':>7} {'helices':>7} {'nodes':>6} {'objective':>10}")
    for r in rows:
        exp = f"{r['s2_exponent']:7.2f}" if "s2_exponent" in r else f"{'':>7}"
        print(f"{r['faces']:7d} " + " ".join(f"{r[f'{s}_s']:9.2f}" for s in STAGES)
              + f" {exp} {r['helices']:7d} {r['nodes']:6d} {r['objective']:10.4g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 4000, 16000, 64000, 100000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON array")
    ap.add_argument("--base", nargs="?", const="main", default=None,
                    help="also run on this git ref (default main), side by side")
    args = ap.parse_args()
    base = None
    if args.base:
        from benchmarks.base import run_at_ref

        base = run_at_ref(args.base, "s2_scale", ["--sizes", *map(str, args.sizes),
                                                  "--repeat", str(args.repeat)])
    rows = run(args.sizes, args.repeat)
    if args.json:
        print(json.dumps(rows))
        return
    _print(rows, "this checkout")
    if base is not None:
        print()
        _print(base, f"base {args.base}")
        print()
        print("S2 seconds now | base | now/base")
        by = {r["target"]: r for r in base}
        for r in rows:
            b = by.get(r["target"])
            if b:
                print(f"{r['faces']:7d} {r['s2_s']:8.2f} | {b['s2_s']:8.2f} | "
                      f"{r['s2_s'] / b['s2_s']:5.2f}")


if __name__ == "__main__":
    main()
