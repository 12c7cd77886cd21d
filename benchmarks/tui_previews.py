"""Terminal preview time (the operator UI's job detail and planner screens): ``mesh_view``
(a job not planned yet), ``stripes_view`` (the stripes on the mesh) and ``graph_view`` (the
knit graph upright with its edges), each on an 80 x 24 preview, CPU seconds (median of
``--repeat``) on the tubes of ``benchmarks.render`` (1k / 10k / 100k faces; the knit graph one
stitch per vertex), now and, side by side in the same run, on ``--base REF``'s code.

The previews used to loop in Python over every face and edge (9 s of CPU for the mesh at 100k
faces, a frozen UI); they now draw through ``planner.export.raster``.

    .venv/bin/python -m benchmarks.tui_previews [--faces 1000 10000 100000] [--base main]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.render import tube_inputs

WIDTH, HEIGHT = 80, 24


def _cpu(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return statistics.median(times)


def measure(faces: int, repeat: int) -> dict:
    from planner.knitgraph.graph import KnitGraph
    from planner.mesh.record import build_mesh
    from station.tui.widgets.preview import graph_view, mesh_view, stripes_view

    with tempfile.TemporaryDirectory() as tmp:
        data = np.load(tube_inputs(faces, Path(tmp) / "tube.npz"))
        v, f = data["vertices"], data["faces"]
    mesh = build_mesh(v, f)
    e = mesh.edges
    forms = {"vertices": v, "faces": f, "edges": e, "time": v[:, 2],
             "sigma_course": v[e[:, 1], 2] - v[e[:, 0], 2],
             "sigma_wale": np.angle(np.exp(1j * (np.arctan2(v[e[:, 1], 1], v[e[:, 1], 0])
                                                 - np.arctan2(v[e[:, 0], 1], v[e[:, 0], 0])))),
             "period_course": 0.3, "period_wale": 2 * np.pi / 12}
    graph = KnitGraph(data["positions"], data["row_in"], data["row_out"], data["col_in"],
                      data["col_out"])
    start = (mesh.loops[0].id,)
    end = tuple(lp.id for lp in mesh.loops[1:])
    return {"faces": len(f), "nodes": graph.n,
            "mesh_view": _cpu(lambda: mesh_view(mesh, start, end, WIDTH, HEIGHT), repeat),
            "stripes_view": _cpu(lambda: stripes_view(forms, WIDTH, HEIGHT), repeat),
            "graph_view": _cpu(lambda: graph_view(graph, WIDTH, HEIGHT), repeat)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, nargs="*", default=[1000, 10_000, 100_000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--base", default="main", help="git ref to compare with ('' = none)")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON (for --base)")
    args = ap.parse_args()
    rows = [measure(n, args.repeat) for n in args.faces]
    if args.json:
        print(json.dumps(rows))
        return
    columns = ["mesh_view", "stripes_view", "graph_view"]
    print(f"terminal previews {WIDTH}x{HEIGHT}, CPU seconds (median of {args.repeat})")
    if args.base:
        from benchmarks.base import print_side_by_side, run_at_ref

        base = run_at_ref(args.base, "tui_previews",
                          ["--faces", *map(str, args.faces), "--repeat", str(args.repeat)])
        print_side_by_side(rows, base, key="faces", columns=columns, base_label=args.base)
    else:
        for r in rows:
            print(r)


if __name__ == "__main__":
    sys.exit(main())
