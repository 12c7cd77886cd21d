"""S2 on the benchmark models, before/after: helices left, objective, knit-graph nodes, S2 CPU s.

    .venv/bin/python -m benchmarks.s2_models [--only NAME ...] [--repeat 1] [--json] [--base REF]

Models: every model of ``benchmarks.knitgraph.MODELS`` (bundled meshes, ../shared's sock and
bunny when present, the six garments) at P = median edge, as ``benchmarks.knitgraph`` runs
them, and every garment of ``planner.garments`` at its own plan periods (``garment@plan``, as
``benchmarks.garments`` plans them). S2 is ``planner.s2.plan_s2`` with its defaults; seconds
are CPU seconds (``time.process_time``) of that call, the median of ``--repeat`` runs. With
``--base REF`` (default ``main``) the same script also runs in a temporary worktree of REF
(``benchmarks.base.run_at_ref``) and both are printed side by side from one run; the
objective column ``Δobj`` is this checkout minus the base (≤ 0: no worse).

Measured (issue 16, ``--repeat 3 --base main``): all 19 models helix-free on both sides with
the same nodes and iterations; |Δobj| ≤ 4e-12 (relative ≤ 4e-16, the round-off of the
symmetric factorisation); S2 CPU 0.5–0.9× main's.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


SHARED = ROOT.parent / "shared" / "meshes"
# the corpus models of benchmarks.knitgraph, named here so that a run at a base ref (whose
# temporary tree has no ../shared beside it) is given the same files by --shared
CORPUS = [("sock", "derived/sock2-tri.obj", "vertex"), ("bunny", "derived/bunny-open-base.obj",
                                                        "vertex")]


def _cases(only: set[str] | None, shared: Path | None):
    """(name, loader) per model; a loader returns (mesh, h, ω_c, ω_w, P_c, P_w)."""
    from benchmarks import knitgraph as kg
    from planner.garments import GARMENTS, make_garment
    from planner.guidance import guidance_forms
    from planner.timefunction import harmonic_time

    def knitgraph_model(rel, how):
        mesh = kg.model_mesh(rel, how)
        start, end, vtx = kg.model_ends(mesh, how)
        h = harmonic_time(mesh, start, end, vtx)
        oc, ow = guidance_forms(mesh, h)
        lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
        P = float(np.median(lengths))
        return mesh, h, oc, ow, P, P

    def garment_plan(name):
        g = make_garment(name)
        h = harmonic_time(g.mesh, g.start, g.end, g.end_vertices or None)
        oc, ow = guidance_forms(g.mesh, h)
        a = g.plan_arguments(Path("unused.obj"))
        return g.mesh, h, oc, ow, float(a["course_height"]), float(a["wale_width"])

    models = [m for m in kg.MODELS if m[0] not in dict((c[0], c) for c in CORPUS)]
    if shared is not None and shared.is_dir():
        models[len(models) - 6:len(models) - 6] = [(n, shared / rel, how) for n, rel, how in CORPUS]
    for name, rel, how in models:
        if not only or name in only:
            yield name, (lambda rel=rel, how=how: knitgraph_model(rel, how))
    for name in GARMENTS:
        if not only or f"{name}@plan" in only:
            yield f"{name}@plan", (lambda name=name: garment_plan(name))


def run(only: set[str] | None, repeat: int, shared: Path | None) -> list[dict]:
    from planner.s2 import plan_s2

    rows = []
    for name, load in _cases(only, shared):
        mesh, h, oc, ow, pc, pw = load()
        times = []
        for _ in range(repeat):  # deterministic: only the time varies between runs
            t0 = time.process_time()
            res = plan_s2(mesh, oc, ow, None, pc, pw, time=h)
            times.append(time.process_time() - t0)
        rows.append({"model": name, "F": mesh.n_faces, "helices": res.helices_after,
                     "objective": float(res.objective), "nodes": int(res.trace.graph.n),
                     "iterations": len(res.log) - 1, "s2_cpu_s": statistics.median(times)})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="model names (knitgraph names, NAME@plan)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--shared", type=Path, default=SHARED,
                    help="the corpus meshes folder (default ../shared/meshes, when present)")
    ap.add_argument("--base", nargs="?", const="main", default=None,
                    help="also run on this git ref (default main), side by side")
    args = ap.parse_args()
    only = set(args.only) if args.only else None
    base = None
    if args.base:
        from benchmarks.base import run_at_ref

        extra = ((["--only", *args.only] if args.only else [])
                 + ["--repeat", str(args.repeat), "--shared", str(args.shared.resolve())])
        base = {r["model"]: r for r in run_at_ref(args.base, "s2_models", extra)}
    rows = run(only, args.repeat, args.shared)
    if args.json:
        print(json.dumps(rows))
        return
    print("S2 per model; seconds are CPU seconds (time.process_time) of plan_s2, median of "
          f"{args.repeat}")
    head = f"{'model':18} {'F':>6} {'hel':>4} {'objective':>11} {'nodes':>6} {'it':>3} {'cpu s':>7}"
    if base is not None:
        head += f" | base {args.base}: {'hel':>4} {'objective':>11} {'nodes':>6} {'it':>3} " \
                f"{'cpu s':>7} {'Δobj':>10}"
    print(head)
    for r in rows:
        line = (f"{r['model']:18} {r['F']:6d} {r['helices']:4d} {r['objective']:11.6g} "
                f"{r['nodes']:6d} {r['iterations']:3d} {r['s2_cpu_s']:7.2f}")
        b = (base or {}).get(r["model"])
        if b is not None:
            line += (f" | {'':>{len(args.base) + 6}}{b['helices']:4d} {b['objective']:11.6g} "
                     f"{b['nodes']:6d} {b['iterations']:3d} {b['s2_cpu_s']:7.2f} "
                     f"{r['objective'] - b['objective']:10.3g}")
        print(line)


if __name__ == "__main__":
    main()
