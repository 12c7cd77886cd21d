"""Issue 11's table: every real garment planned as ``knit-station plan`` plans it by default.

Models: the bunny and the sock of ``../shared`` (where present), the bundled cactus and BFF
hemisphere (``tests/data/meshes``), and the parametric garments (``planner.garments``: sleeve,
sock, mitten, glove, hat, sweater; the splits of the issue are the mitten's thumb, the glove's
five fingers and the sweater's sleeves and neck). Each is planned with ``plan_mesh`` and the
default parameters (S2, the default time function, relaxed positions, the virtual-bed check and
the peer check where the peer is installed), without pictures; a mesh's periods are its median
edge length, a garment's are its own. The columns come from what ``plan`` writes
(``report.json``, ``knitgraph.txt``): nodes, dead ends (this checkout's
``planner.knitgraph.deadends`` on the written graph, so a base that predates it is counted the
same way), helices, the share of course and of wale edges within 10 % of their target, the
time function used, peer errors and peer warnings (hook or float ones in brackets), carriage
passes, transfers, and seconds: the whole plan (median of ``--repeat``), the peer check's part
and the rest. Targets (issue 11): 0 dead ends, 0 peer errors or warnings, both shares >= 90 %,
the bunny's plan within 10 % of the time the issue was filed with.

``--base REF`` runs the same workload on REF's product code in the same run
(``benchmarks.base.run_at_ref``) and prints both side by side with ratios; REF without
``planner.garments`` has no garment rows, REF without ``time`` plans harmonic. ``--rounds N``
lets the two take turns N times and prints the medians (the seconds of one side alone drift
with the machine's load by 20 % and more between minutes).

Run: ``.venv/bin/python -m benchmarks.real_garments [--repeat 3] [--only bunny] [--base REF
[--rounds 3]]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# the workload is this checkout's, also when run on a base's code (benchmarks.base.run_at_ref)
ROOT = Path(os.environ.get("KNIT_BENCH_ROOT", Path(__file__).resolve().parents[1]))
BUNDLED = ROOT / "tests" / "data" / "meshes"
SHARED = ROOT.parent / "shared" / "meshes"
COLUMNS = ["nodes", "dead_ends", "helices", "course_pct", "wale_pct", "time", "peer_errors",
           "peer_warnings", "hook_float_warnings", "passes", "transfers", "plan_s", "peer_s",
           "plan_less_peer_s"]


def models() -> list[tuple[str, Path | None, str]]:
    """(name, mesh file or None for a garment, how the ends are chosen)."""
    out: list[tuple[str, Path | None, str]] = []
    for name, path, how in (("bunny", SHARED / "derived" / "bunny-open-base.obj", "vertex"),
                            ("sock", SHARED / "derived" / "sock2-tri.obj", "vertex"),
                            ("cactus", BUNDLED / "misc-cactus.obj", "cactus"),
                            ("hemisphere-bff", BUNDLED / "hemisphere-bff.obj", "vertex")):
        if path.exists():
            out.append((name, path, how))
    try:  # the parametric garments, where this tree has them
        from planner.garments import GARMENTS
    except ImportError:
        GARMENTS = {}
    out += [(f"garment-{g}", None, f"garment:{g}") for g in GARMENTS]
    return out


def params_for(name: str, path: Path | None, how: str):
    """The mesh (or garment) and ``PlanParams`` of ``plan``'s defaults, for this tree's API."""
    from benchmarks.knitgraph import model_ends
    from planner.pipeline import PlanParams

    if path is None:
        from planner.garments import make_garment
        from station.garment_jobs import garment_plan_params

        gm = make_garment(how.split(":", 1)[1])
        params = garment_plan_params(gm.plan_arguments(f"{gm.name}.obj"))
        return gm.mesh, dataclasses.replace(params, render=False)
    from planner.mesh.load import load_mesh

    mesh = load_mesh(path)
    start, end, vtx = model_ends(mesh, how)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    period = float(np.median(lengths))
    fields = {f.name for f in dataclasses.fields(PlanParams)}
    kw = {"start": tuple(start), "end": tuple(end), "course_height": period,
          "wale_width": period, "strategy": "s2", "render": False}
    if vtx is not None:
        kw["end_vertices"] = tuple(int(v) for v in vtx)
    return mesh, PlanParams(**{k: v for k, v in kw.items() if k in fields})


def measure(name: str, path: Path | None, how: str, repeat: int) -> dict:
    """One model: the figures of the module docstring."""
    from benchmarks.evenness import dead_ends_now
    from planner.knitgraph import read_knitgraph
    from planner.pipeline import plan_mesh

    mesh, params = params_for(name, path, how)
    seconds, peer_seconds = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix="knit-bench-") as tmp:
            t0 = time.perf_counter()
            try:
                plan_mesh(mesh, params, tmp)
            except Exception as exc:  # noqa: BLE001 - a refusal is a row of the table
                return {"model": name, "error": " ".join(str(exc).split())[:140]}
            seconds.append(time.perf_counter() - t0)
            report = json.loads((Path(tmp) / "report.json").read_text())
            graph = read_knitgraph(Path(tmp) / "knitgraph.txt")
        stages = {s["name"]: s["seconds"] for s in report["stages"]}
        peer_seconds.append(stages.get("peer_check", 0.0))
    extra = report["extra"]
    stats, peer = extra["edge_stats"], extra.get("peer_check") or {}
    sched = extra.get("schedule") or {}
    kind = (extra.get("time_auto") or {}).get("chosen") or report["params"].get("time",
                                                                                 "harmonic")
    plan_s, peer_s = statistics.median(seconds), statistics.median(peer_seconds)
    return {"model": name, "nodes": graph.n, "dead_ends": dead_ends_now(graph),
            "helices": len(extra.get("check", {}).get("helices", [])),
            "course_pct": 100 * stats["course"]["within_10pct"],
            "wale_pct": 100 * stats["wale"]["within_10pct"], "time": kind,
            "peer_errors": len(peer.get("errors", [])) if peer else None,
            "peer_warnings": sum(peer.get("warning_counts", {}).values()) if peer else None,
            "hook_float_warnings": peer.get("hook_or_float_warnings") if peer else None,
            "passes": sched.get("passes"), "transfers": sched.get("transfers"),
            "plan_s": plan_s, "peer_s": peer_s, "plan_less_peer_s": plan_s - peer_s}


def print_table(rows: list[dict]) -> None:
    print(f"{'model':16} {'nodes':>6} {'dead':>4} {'hel':>3} {'course':>7} {'wale':>7} "
          f"{'time':9} {'peer e/w(hf)':>12} {'passes':>6} {'xfers':>6} {'plan s':>7} "
          f"{'peer s':>6} {'rest s':>6}")
    for r in rows:
        if "error" in r:
            print(f"{r['model']:16} failed: {r['error']}")
            continue
        peer = ("-" if r["peer_errors"] is None else
                f"{r['peer_errors']}/{r['peer_warnings']}({r['hook_float_warnings']})")
        print(f"{r['model']:16} {r['nodes']:6d} {r['dead_ends']:4d} {r['helices']:3d} "
              f"{r['course_pct']:6.1f}% {r['wale_pct']:6.1f}% {r['time']:9} {peer:>12} "
              f"{r['passes'] or '-':>6} {r['transfers'] or '-':>6} {r['plan_s']:7.2f} "
              f"{r['peer_s']:6.2f} {r['plan_less_peer_s']:6.2f}")


TIMES = ("plan_s", "peer_s", "plan_less_peer_s")


def median_rows(rounds: list[list[dict]]) -> list[dict]:
    """Each model's row of the first round with the seconds replaced by their median over the
    rounds (the other figures are the same every round: the plans are deterministic)."""
    out = []
    for i, first in enumerate(rounds[0]):
        row = dict(first)
        for key in TIMES:
            got = [r[i][key] for r in rounds if key in r[i]]
            if got:
                row[key] = statistics.median(got)
        out.append(row)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="plans per model and round")
    ap.add_argument("--rounds", type=int, default=1,
                    help="with --base: this checkout and REF taking turns this many times "
                         "(the medians are printed; load changes hit both alike)")
    ap.add_argument("--only", nargs="*", help="model names (e.g. bunny garment-glove)")
    ap.add_argument("--base", metavar="REF", help="also run REF's code, side by side")
    ap.add_argument("--json", action="store_true", help="print the rows as one JSON array")
    args = ap.parse_args(argv)
    chosen = [m for m in models() if not args.only or m[0] in args.only]
    now_rounds: list[list[dict]] = []
    base_rounds: list[list[dict]] = []
    for _ in range(max(1, args.rounds) if args.base else 1):
        rows = []
        for name, path, how in chosen:
            print(f"planning {name} ...", file=sys.stderr, flush=True)
            rows.append(measure(name, path, how, args.repeat))
        now_rounds.append(rows)
        if args.base:
            from benchmarks.base import run_at_ref

            extra = ["--repeat", str(args.repeat)] + (["--only", *args.only] if args.only
                                                      else [])
            base_rounds.append(run_at_ref(args.base, "real_garments", extra))
    rows = median_rows(now_rounds)
    if args.json:
        print(json.dumps(rows))
        return 0
    print_table(rows)
    if args.base:
        from benchmarks.base import print_side_by_side

        base_rows = median_rows(base_rounds)
        print(f"\nat {args.base}:")
        print_table(base_rows)
        print()
        print_side_by_side(rows, base_rows, key="model",
                           columns=["wale_pct", "course_pct", "transfers", "plan_s",
                                    "plan_less_peer_s"], base_label=args.base)
    return 0


if __name__ == "__main__":
    sys.exit(main())
