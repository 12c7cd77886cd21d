"""Knit-graph benchmark beside the paper's Table 1 (issue 3): S2 with automatic helix
elimination on every open mesh of MODELS: the bundled ones (tests/data), the garments, and
../shared when present.

Prints, per model: V, F, strategy, integer count (course form, as the paper counts), solve
seconds (Knöppel start + wale refinement + fixed-integer solves + the helix loop, tracing
included; the median of ``--repeat`` runs), S2
iterations, helices before/after, share of knit graph edges within 10 % of their target (all,
course, wale; 3-D chords), the same share with lengths measured along
the surface (``srf``: all, course, wale; ``TraceResult.surface_lengths``), the same share of
3-D chords after the relaxed embedding (``rlx``: all, course, wale; ``planner.trace.relax``,
what ``plan`` writes; its acceptance keeps the share with course edges measured along the
surface from falling, so the chord share can drop a little, e.g. on the 6-sided curved
cylinder), the relaxed course share
measured along the surface (``rsc``: for a relaxed node the arc difference along its row is
exact, while chords on the 6-sided curved-cylinder tube cut corners), the largest slide along
a row (``slide``, in P) and the relaxation's seconds, nodes,
objective and lower bound, and the knittability
verdict. Periods are a fixed multiple of the median edge length (printed), so the number of
stitches follows the mesh resolution. Meshes with one opening end at every protrusion tip
(``planner.ends``; ``--single-end``: at the one vertex farthest from the opening).
Run: ``.venv/bin/python -m benchmarks.knitgraph [--factor F]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.ends import protrusion_tips  # noqa: E402
from planner.guidance import guidance_forms  # noqa: E402
from planner.knitgraph.stats import edge_stats  # noqa: E402
from planner.mesh.load import load_mesh  # noqa: E402
from planner.s2 import plan_s2  # noqa: E402
from planner.timefunction import harmonic_time  # noqa: E402
from planner.trace.relax import relax_rows  # noqa: E402

SHARED = ROOT.parent / "shared" / "meshes"
PAPER = {  # Table 1: strategy, V, F, integers, seconds
    "curved-cylinder": ("S2", 54, 96, 97, "< 5"), "hemisphere": ("S2", 224, 384, 385, "40"),
    "sock": ("S2", 279, 538, 98, "21"), "cactus": ("S2", 391, 736, 738, "35"),
    "bunny": ("S2", 2669, 5228, 5230, "287"), "cylinder": ("S1", 270, 580, 3, "< 1"),
}
BUNDLED = ROOT / "tests" / "data" / "meshes"
# name, file, how to pick the start/end (see model_ends). Bundled meshes always; the sock and the
# bunny come from the optional ../shared corpus when it is present; every bundled garment.
MODELS = [
    ("curved-cylinder", BUNDLED / "curved-cylinder-9x6.obj", "loops"),
    ("cylinder", BUNDLED / "cylinder-27x10.obj", "loops"),
    ("hemisphere", BUNDLED / "hemisphere-7x32.obj", "loops"),
    ("hemisphere-bff", BUNDLED / "hemisphere-bff.obj", "vertex"),
    ("cactus", BUNDLED / "misc-cactus.obj", "cactus"),
]
if SHARED.is_dir():
    MODELS += [("sock", SHARED / "derived" / "sock2-tri.obj", "vertex"),
               ("bunny", SHARED / "derived" / "bunny-open-base.obj", "vertex")]
MODELS += [(f"garment-{g}", Path(tempfile.gettempdir()) / "knit-station-bench" / f"{g}.obj",
            f"garment:{g}") for g in ("sleeve", "sock", "mitten", "glove", "hat", "sweater")]


def garment_file(path: Path, name: str) -> Path:
    """Write garment ``name`` (default measurements) to ``path``."""
    from planner.garments import make_garment

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(make_garment(name).obj_text(), encoding="utf-8")
    return path


def model_mesh(rel: Path, how: str):
    """Load a model of ``MODELS`` (writing a garment's mesh first)."""
    if how.startswith("garment:"):
        garment_file(rel, how.split(":", 1)[1])
    return load_mesh(rel)


def model_ends(mesh, how, tips: bool = True):
    """(start loops, end loops, end vertices or None). A mesh with one opening ends at every
    protrusion tip (``planner.ends``, as ``plan --end-tips``); ``tips=False`` keeps the single
    vertex farthest along the surface (the first session's choice)."""
    loops = mesh.loops
    if how.startswith("garment:"):  # the garment's own plan arguments
        from planner.garments import make_garment

        g = make_garment(how.split(":", 1)[1])
        return g.start, g.end, (g.end_vertices or None)
    if how == "loops":  # start on the longer loop (the hemisphere band starts at the equator)
        order = sorted(loops, key=lambda lp: -lp.length)
        return [order[0].id], [lp.id for lp in order[1:]], None
    if how == "cactus":  # trunk bottom (lowest loop) starts, the two arm tips end
        order = sorted(loops, key=lambda lp: lp.centroid[np.argmax(np.ptp(mesh.vertices, 0))])
        return [order[0].id], [lp.id for lp in order[1:]], None
    start = loops[0]
    if tips:
        return [start.id], [], protrusion_tips(mesh, [start.id])
    i, j = mesh.edges.T
    g = sp.csr_matrix((np.linalg.norm(mesh.vertices[j] - mesh.vertices[i], axis=1), (i, j)),
                      shape=(mesh.n_vertices,) * 2)
    dist = dijkstra(g, directed=False, indices=start.vertices, min_only=True)
    return [start.id], [], [int(np.argmax(dist))]




def run(factor: float, names: set[str] | None, max_iterations: int, repeat: int = 1,
        tips: bool = True) -> None:
    head = (f"{'model':16} {'strat':5} {'V':>5} {'F':>5} {'ints':>6} {'sec':>6} {'it':>3} "
            f"{'hel0':>4} {'hel':>4} {'<10%':>6} {'crs':>6} {'wal':>6} {'srf':>6} {'crs':>6} "
            f"{'wal':>6} {'rlx':>6} {'crs':>6} {'wal':>6} {'rsc':>6} {'slide':>5} {'rsec':>5} "
            f"{'nodes':>6} {'dead':>4} {'mend':>4} {'P':>7} {'obj':>9} {'lb':>9} ok   "
            "| paper: V F ints sec")
    print(head)
    print("-" * len(head))
    for name, rel, how in MODELS:
        if names and name not in names:
            continue
        mesh = model_mesh(rel, how)
        start, end, vtx = model_ends(mesh, how, tips)
        h = harmonic_time(mesh, start, end, vtx)
        oc, ow = guidance_forms(mesh, h)
        lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
        P = factor * float(np.median(lengths))
        times = []
        for _ in range(repeat):  # the S2 run is deterministic: only its time varies
            t0 = time.perf_counter()
            res = plan_s2(mesh, oc, ow, None, P, P, time=h, max_iterations=max_iterations)
            times.append(time.perf_counter() - t0)
        sec = float(np.median(times))
        st = edge_stats(res.trace.graph, P, P)
        ss = edge_stats(res.trace.graph, P, P, lengths=res.trace.surface_lengths())
        rel = relax_rows(mesh, res.trace, P, P)
        sr = edge_stats(rel.graph(res.trace.graph), P, P)
        mended = sum(w.startswith("dead end") for w in res.trace.warnings)
        paper = PAPER.get(name)
        ref = f"{paper[1]} {paper[2]} {paper[3]} {paper[4]} ({paper[0]})" if paper else "-"
        ints = res.course_system.n_integers
        print(f"{name:16} {'S2':5} {mesh.n_vertices:5d} {mesh.n_faces:5d} {ints:6d} "
              f"{sec:6.2f} {len(res.log) - 1:3d} {res.helices_before:4d} {res.helices_after:4d} "
              f"{100 * st.within:5.1f}% {100 * st.course.within:5.1f}% "
              f"{100 * st.wale.within:5.1f}% {100 * ss.within:5.1f}% "
              f"{100 * ss.course.within:5.1f}% "
              f"{100 * ss.wale.within:5.1f}% {100 * sr.within:5.1f}% "
              f"{100 * sr.course.within:5.1f}% {100 * sr.wale.within:5.1f}% "
              f"{100 * rel.surface['course_within_10pct']:5.1f}% {rel.max_slide:5.2f} "
              f"{rel.seconds:5.2f} {res.trace.graph.n:6d} {len(res.check.dead_ends):4d} "
              f"{mended:4d} {P:7.3g} "
              f"{res.objective:9.4g} {res.lower_bound:9.3g} {'yes' if res.check.ok else 'NO '}"
              f"  | {ref}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, default=1.0,
                    help="period as a multiple of the median edge length (default 1)")
    ap.add_argument("--single-end", action="store_true",
                    help="one-opening meshes end at the farthest vertex, not at every tip")
    ap.add_argument("--only", nargs="*", help="model names to run")
    ap.add_argument("--max-iterations", type=int, default=15)
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs per model; sec is their median (default 1)")
    args = ap.parse_args()
    run(args.factor, set(args.only) if args.only else None, args.max_iterations, args.repeat,
        not args.single_end)


if __name__ == "__main__":
    main()
