"""S2 on the bunny with both time functions, CPU split into course tracing and the rest.

    .venv/bin/python -m benchmarks.s2_moves [--repeat 5] [--base REF] [--mesh OBJ] [--period P]

The workload of ``knit-station plan``'s default ``--time auto`` on the bunny: ``plan_s2`` with
the harmonic and with the distance time function (``planner.timefunction.time_function``,
start loop 0, protrusion tips as end vertices) at P = 4.42 for both forms. Seconds are CPU
seconds (``time.process_time``) of that call, median of ``--repeat`` runs; ``trace s`` is the
part spent in ``planner.s2.tracing.CourseTracer`` calls (the knit-graph traces), ``rest s``
the other part (Knöppel start, wale refinement, move scoring, restore, bounds), which is what
the S2 move code (``planner.s2.mover``, ``green``, ``restore``, ``refine``, ``moves``) costs.
With ``--base REF`` the same script also runs on REF's product code (``benchmarks.base``) and
both are printed side by side from one run, with ``rest`` ratios (base / now: > 1 is faster).

Measured (speed-mover branch vs 651cd81, a 2-core machine shared with two other jobs, so the
seconds are pessimistic and drift between the base's run and this one; the figures below are
medians of 7 runs alternating base and branch): harmonic rest 3.04 → 1.76 s (1.73×), distance
rest 1.18 → 1.14 s (1.04×: its rest is mostly the wale refinement's back-solves, one per
Green's column, which stay), both 4.37 → 2.90 s (1.51×); tracing (unchanged code) 1.10 / 0.30
s on both sides; the same nodes, iterations and objective (Δobj = 0).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BUNNY = ROOT.parent / "shared" / "meshes" / "derived" / "bunny-open-base.obj"
KINDS = ("harmonic", "distance")


@contextmanager
def tracing_clock(seconds: list[float]):
    """While active, the CPU seconds of every ``CourseTracer`` call are added to
    ``seconds[0]`` (the tracer's ``__call__`` wrapped, restored on exit)."""
    from planner.s2 import tracing

    original = tracing.CourseTracer.__call__

    def timed(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return original(self, *args, **kwargs)
        finally:
            seconds[0] += time.process_time() - t0

    tracing.CourseTracer.__call__ = timed
    try:
        yield
    finally:
        tracing.CourseTracer.__call__ = original


def run(mesh_path: Path, period: float, repeat: int) -> list[dict]:
    from planner.ends import protrusion_tips
    from planner.guidance import guidance_forms
    from planner.mesh.load import load_mesh
    from planner.s2 import plan_s2
    from planner.timefunction import time_function

    mesh = load_mesh(str(mesh_path))
    start = [0]
    tips = protrusion_tips(mesh, start)
    rows = []
    for kind in KINDS:
        h = time_function(mesh, start, [], tips, kind)
        oc, ow = guidance_forms(mesh, h)
        total, traced = [], []
        for _ in range(repeat):  # deterministic: only the time varies between runs
            spent = [0.0]
            with tracing_clock(spent):
                t0 = time.process_time()
                res = plan_s2(mesh, oc, ow, None, period, period, time=h)
                total.append(time.process_time() - t0)
            traced.append(spent[0])
        rest = [t - s for t, s in zip(total, traced, strict=True)]
        rows.append({"time": kind, "objective": float(res.objective),
                     "nodes": int(res.trace.graph.n), "iterations": len(res.log) - 1,
                     "helices": res.helices_after, "s2_cpu_s": statistics.median(total),
                     "trace_cpu_s": statistics.median(traced),
                     "rest_cpu_s": statistics.median(rest)})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mesh", type=Path, default=BUNNY)
    ap.add_argument("--period", type=float, default=4.42)
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--base", nargs="?", const="main", default=None,
                    help="also run on this git ref (default main), side by side")
    args = ap.parse_args()
    if not args.mesh.is_file():
        raise SystemExit(f"benchmarks.s2_moves: no mesh at {args.mesh} (the bunny comes from "
                         "the ../shared corpus; give another with --mesh OBJ)")
    base = None
    if args.base:
        from benchmarks.base import run_at_ref

        extra = ["--repeat", str(args.repeat), "--mesh", str(args.mesh.resolve()),
                 "--period", str(args.period)]
        base = {r["time"]: r for r in run_at_ref(args.base, "s2_moves", extra)}
    rows = run(args.mesh, args.period, args.repeat)
    if args.json:
        print(json.dumps(rows))
        return
    print(f"plan_s2 on {args.mesh.name}, P = {args.period}; CPU seconds, median of "
          f"{args.repeat}")
    head = f"{'time':9} {'nodes':>6} {'it':>3} {'objective':>12} {'s2 s':>6} {'trace s':>8} " \
           f"{'rest s':>7}"
    if base is not None:
        head += f" | base {args.base}: {'nodes':>6} {'it':>3} {'s2 s':>6} {'trace s':>8} " \
                f"{'rest s':>7} {'Δobj':>9} {'rest×':>6}"
    print(head)
    for r in rows:
        line = (f"{r['time']:9} {r['nodes']:6d} {r['iterations']:3d} {r['objective']:12.6g} "
                f"{r['s2_cpu_s']:6.2f} {r['trace_cpu_s']:8.2f} {r['rest_cpu_s']:7.2f}")
        b = (base or {}).get(r["time"])
        if b is not None:
            line += (f" | {'':>{len(args.base) + 6}}{b['nodes']:6d} {b['iterations']:3d} "
                     f"{b['s2_cpu_s']:6.2f} {b['trace_cpu_s']:8.2f} {b['rest_cpu_s']:7.2f} "
                     f"{r['objective'] - b['objective']:9.2g} "
                     f"{b['rest_cpu_s'] / r['rest_cpu_s']:6.2f}")
        print(line)


if __name__ == "__main__":
    main()
