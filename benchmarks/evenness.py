"""Dead ends and stitch evenness per model (issue 11, items 3, 4 and 6), with the plan time.

For every model: S2 (or S1 with auto-pairing, ``--strategy s1-autopair``) as
``benchmarks.knitgraph`` runs it (periods = ``--factor`` × the median edge; meshes with one
opening end at every protrusion tip), the relaxed embedding ``plan`` writes, the knit check and
the scheduler. Columns: nodes, dead ends left (``planner.knitgraph.deadends``), dead ends the
tracer mended (its "dead end ..." warnings), helices, the knit check's verdict, the share of
course and of wale edges within 10 % of their target (3-D chords of the relaxed embedding, as
``report.json`` ``extra.edge_stats``), passes and transfers of the scheduled program, and the
planner's seconds (forms + trace + check, the median of ``--repeat`` runs; relax and schedule
not included). Targets: 0 dead ends, both shares ≥ 90 %.

``--base DIR`` (a checkout of earlier code, e.g. ``git worktree add /tmp/base main``) runs
every model with that code too, in the same run, the two alternating run by run, and prints
both side by side with the ratio of the plan seconds (current / base). ``--mesh FILE`` (any
number, optionally ``FILE:START`` with START the start loop) measures other meshes, ending at
their tips. Where the tree has ``planner.garments``, every garment is measured too
(``garment-NAME``: its own mesh, start, ends and periods, ``--factor`` × its course height).

Models: the shared meshes of ``benchmarks.knitgraph`` (``../shared``) where present and the
bundled ones (``tests/data/meshes``: cactus, BFF hemisphere, the Table 1 primitives).
``--time distance`` plans with the geodesic-distance time function
(``planner.timefunction.distance_time``) instead of the harmonic one; a base checkout without
it runs harmonic (and the header says so).
Run: ``.venv/bin/python -m benchmarks.evenness [--only bunny] [--base /tmp/base] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "tests" / "data" / "meshes"


def _models(extra: list[str]) -> list[tuple[str, Path, str]]:
    """(name, mesh file, how the ends are chosen: ``benchmarks.knitgraph.model_ends``)."""
    from benchmarks.knitgraph import MODELS, SHARED

    out = []
    for name, rel, how in MODELS:
        path = SHARED / rel
        if not path.exists():
            path = BUNDLED / Path(rel).name
        if path.exists():
            out.append((name, path, how))
    for spec in extra:
        file, _, start = spec.partition(":")
        out.append((Path(file).stem, Path(file), f"vertex:{start or 0}"))
    try:  # the parametric garments, where this tree has them
        from planner.garments import GARMENTS
    except ImportError:
        GARMENTS = {}
    have = {name for name, _, _ in out}  # MODELS lists the garments too once they are written
    out += [(f"garment-{name}", Path(name), f"garment:{name}") for name in GARMENTS
            if f"garment-{name}" not in have]
    return out


def measure(mesh_path: str, how: str, factor: float, strategy: str, repeat: int,
            time_kind: str = "harmonic") -> dict:
    """One model with the code on sys.path: figures of the module docstring."""
    import numpy as np

    from benchmarks.knitgraph import model_ends
    from planner.ends import protrusion_tips
    from planner.guidance import guidance_forms
    from planner.knitgraph.check import check_knitgraph
    from planner.knitgraph.stats import edge_stats
    from planner.mesh.load import load_mesh
    from planner.profile import MachineProfile
    from planner.schedule import schedule_knitgraph
    from planner.timefunction import harmonic_time
    from planner.trace.relax import relax_rows

    period = None
    if how.startswith("garment:"):  # its own mesh, ends and periods (``planner.garments``)
        from planner.garments import make_garment

        gm = make_garment(how.split(":", 1)[1])
        mesh, start, end = gm.mesh, list(gm.start), list(gm.end)
        vtx = list(gm.end_vertices) or None
        period = factor * float(gm.values["course_height"])
    elif how.startswith("vertex:"):
        mesh = load_mesh(mesh_path)
        start = [int(how.split(":")[1])]
        end, vtx = [], protrusion_tips(mesh, start)
    else:
        mesh = load_mesh(mesh_path)
        start, end, vtx = model_ends(mesh, how)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths)) if period is None else period
    try:  # the time functions of this tree; a base checkout may only have the harmonic one
        from planner.timefunction import time_function
    except ImportError:
        def time_function(mesh, start, end, vtx, kind):
            return harmonic_time(mesh, start, end, vtx)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        h = time_function(mesh, start, end, vtx, time_kind)
        oc, ow = guidance_forms(mesh, h)
        if strategy == "s2":
            from planner.s2 import plan_s2

            res = plan_s2(mesh, oc, ow, None, P, P, time=h)
        else:
            from planner.s2.autopair import auto_pair_s1

            res = auto_pair_s1(mesh, oc, ow, None, P, P, time=h)
        tr = res.trace
        rep = check_knitgraph(tr.graph, tr.row_ends)
        times.append(time.perf_counter() - t0)
    graph = relax_rows(mesh, tr, P, P).graph(tr.graph)
    st = edge_stats(graph, P, P)
    dead = dead_ends_now(tr.graph)  # the current definition, also for base code without it
    out = {"nodes": tr.graph.n, "dead": dead,
           "mended": sum(w.startswith("dead end") for w in tr.warnings),
           "helices": len(rep.helices), "ok": rep.ok and not dead, "course": st.course.within,
           "wale": st.wale.within, "passes": -1, "transfers": -1,
           "seconds": float(np.median(times))}
    if not rep.problems and not rep.helices:
        try:
            sched = schedule_knitgraph(graph, MachineProfile())
            out["passes"], out["transfers"] = sched.passes, sched.transfers
        except Exception as exc:  # noqa: BLE001 - a refusal is a figure here, not a crash
            out["schedule_error"] = str(exc).splitlines()[0][:120]
    return out


def dead_ends_now(graph) -> int:
    """Dead ends by this checkout's ``planner/knitgraph/deadends.py``, loaded from its file (a
    base being measured may predate it; under ``benchmarks.base.run_at_ref`` this checkout is
    ``KNIT_BENCH_ROOT``)."""
    import importlib.util
    import os

    here = Path(os.environ.get("KNIT_BENCH_ROOT", ROOT))
    spec = importlib.util.spec_from_file_location(
        "_deadends_now", here / "planner" / "knitgraph" / "deadends.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return len(mod.dead_ends(graph))


def _run(code: Path, args: list[str]) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker",
                          "--code", str(code), *args], capture_output=True, text=True)
    if out.returncode:
        return {"error": (out.stderr.strip().splitlines() or ["?"])[-1][:120]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def _row(name: str, r: dict) -> str:
    if "error" in r:
        return f"{name:18} failed: {r['error']}"
    return (f"{name:18} {r['nodes']:6d} {r['dead']:4d} {r['mended']:4d} {r['helices']:3d} "
            f"{'yes' if r['ok'] else 'NO ':3} {100 * r['course']:6.1f}% {100 * r['wale']:6.1f}% "
            f"{r['passes']:6d} {r['transfers']:6d} {r['seconds']:7.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, default=1.0)
    ap.add_argument("--strategy", choices=("s2", "s1-autopair"), default="s2")
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--mesh", nargs="*", default=[], help="FILE or FILE:START (one opening)")
    ap.add_argument("--base", type=Path, help="a checkout of earlier code, run side by side")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--time", choices=("harmonic", "distance"), default="harmonic",
                    help="time function (planner.timefunction)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--code", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--path", help=argparse.SUPPRESS)
    ap.add_argument("--how", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        sys.path.insert(0, str(args.code))
        print(json.dumps(measure(args.path, args.how, args.factor, args.strategy, 1, args.time)))
        return
    head = (f"{'model':18} {'nodes':>6} {'dead':>4} {'mend':>4} {'hel':>3} ok  {'course':>7} "
            f"{'wale':>7} {'passes':>6} {'xfers':>6} {'sec':>7}")
    print(f"strategy {args.strategy}, factor {args.factor}, {args.time} time: shares of the "
          "relaxed embedding (3-D chords) within 10 %")
    print(head + ("   | base: " + head[19:] + "  ratio" if args.base else ""))
    for name, path, how in _models(args.mesh):
        if args.only and name not in args.only:
            continue
        job = ["--path", str(path), "--how", how, "--factor", str(args.factor),
               "--strategy", args.strategy, "--time", args.time]
        runs: dict[str, list[dict]] = {"new": [], "base": []}
        for _ in range(args.repeat):  # alternate, so load changes hit both alike
            runs["new"].append(_run(ROOT, job))
            if args.base:
                runs["base"].append(_run(args.base, job))
        line = _row(name, _median(runs["new"]))
        if args.base:
            b = _median(runs["base"])
            n = _median(runs["new"])
            ratio = (n["seconds"] / b["seconds"]) if "error" not in b and "error" not in n \
                else float("nan")
            line += "   | " + _row("", b)[19:] + f"  {ratio:5.2f}"
        print(line, flush=True)


def _median(runs: list[dict]) -> dict:
    ok = [r for r in runs if "error" not in r]
    if not ok:
        return runs[0]
    out = dict(ok[0])
    out["seconds"] = sorted(r["seconds"] for r in ok)[len(ok) // 2]
    return out


if __name__ == "__main__":
    main()
