"""Each bundled garment planned at its default measurements and period, the way ``knit-station
garment NAME --json`` tells ``plan`` to: mesh size, knit-graph nodes and rows, S2 plan seconds
(median of ``--repeat``, the whole ``plan_mesh`` without pictures), helices left, and the share
of edges within 10 % of their target (all / course / wale, the written positions).

The time function is the garment's own (``auto``, as its plan arguments say); ``--time
harmonic|distance`` forces one (``plan --time``).

Run: ``.venv/bin/python -m benchmarks.garments [--repeat 3] [--only sock glove] [--time T]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.garments import GARMENTS, make_garment  # noqa: E402
from planner.params import PlanParams  # noqa: E402
from planner.pipeline import plan_mesh  # noqa: E402


def plan_once(name: str, work: Path, time_kind: str | None = None) -> tuple[float, dict]:
    g = make_garment(name)
    mesh_path = work / f"{name}.obj"
    mesh_path.write_text(g.obj_text(), encoding="utf-8")
    a = g.plan_arguments(mesh_path)
    ends = {"end": tuple(a["end"])} if a["end"] else {"end_vertices": tuple(a["end_vertices"])}
    params = PlanParams(start=tuple(a["start"]), **ends, course_height=a["course_height"],
                        wale_width=a["wale_width"], strategy="s2", render=False,
                        time=time_kind or a.get("time", "harmonic"))
    t0 = time.perf_counter()
    result = plan_mesh(mesh_path, params, work / name)
    seconds = time.perf_counter() - t0
    report = json.loads((work / name / "report.json").read_text())
    ex = report["extra"]
    es = ex["edge_stats"]
    return seconds, {"V": g.mesh.n_vertices, "F": g.mesh.n_faces,
                     "period": a["course_height"], "nodes": result.check.nodes,
                     "rows": result.check.rows, "ok": result.check.ok,
                     "helices": ex.get("s2", {}).get("helices_after"),
                     "within": (es["within_10pct"], es["course"]["within_10pct"],
                                es["wale"]["within_10pct"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", choices=sorted(GARMENTS))
    ap.add_argument("--time", choices=("harmonic", "distance", "auto"), default=None,
                    help="time function (default: the garment's own, auto)")
    args = ap.parse_args()
    print(f"{'garment':<8} {'V':>5} {'F':>5} {'P mm':>5} {'nodes':>6} {'rows':>5} "
          f"{'plan s':>7} {'helices':>7} {'check':>5}  within 10 % all / course / wale")
    for name in args.only or GARMENTS:
        times, fig = [], {}
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory() as tmp:
                s, fig = plan_once(name, Path(tmp), args.time)
            times.append(s)
        w = fig["within"]
        print(f"{name:<8} {fig['V']:>5} {fig['F']:>5} {fig['period']:>5g} {fig['nodes']:>6} "
              f"{fig['rows']:>5} {statistics.median(times):>7.2f} {fig['helices']!s:>7} "
              f"{'ok' if fig['ok'] else 'FAIL':>5}  {w[0]:.1%} / {w[1]:.1%} / {w[2]:.1%}")


if __name__ == "__main__":
    main()
