"""Wale indices of S2 (issue 3): Knöppel start and refinement, alone and inside the whole S2.

Per model and period factor F (P = F × median edge, as ``benchmarks/knitgraph.py``), for the
plain eigenvector start (``phase_wale(unit=False)``) and the unit-modulus one (the default),
each followed by ``refine_indices`` (8 rounds, every face movable): the wale objective
‖W(σ_w−ω_w)‖² before/after the refinement, the area share where |∇β| is within 10 % of 1
(``planner.s2.wale_quality``) with its 5/50/95 percentiles, seconds of the phase and of the
refinement, and back-solves spent. ``--full`` adds the whole ``plan_s2`` run: course edges
within 10 % of P_w (3-D chords), the share of course edges in rows whose mean spacing is within
10 % (the per-row stitch count), wale edges within 10 %, helices left, whether the S2 loop
undid the refinement, S2 seconds. Run: ``.venv/bin/python -m benchmarks.s2_wales --factor 1
0.5 [--only NAMES] [--full]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.knitgraph import MODELS, model_ends, model_mesh  # noqa: E402
from planner.constraints import ConstraintSet, compile_system  # noqa: E402
from planner.dec import energy_weights  # noqa: E402
from planner.guidance import guidance_forms  # noqa: E402
from planner.knitgraph.stats import edge_stats  # noqa: E402
from planner.s2 import plan_s2  # noqa: E402
from planner.s2.form import S2Form, with_free_faces  # noqa: E402
from planner.s2.knoppel import phase_wale, stripe_form  # noqa: E402
from planner.s2.mover import Mover  # noqa: E402
from planner.s2.refine import face_neighbours, refine_indices  # noqa: E402
from planner.s2.wale_quality import form_vectors, unit_share  # noqa: E402
from planner.timefunction import harmonic_time  # noqa: E402


def _row_share(res, period: float) -> float:
    """Share of course edges whose row's mean surface spacing is within 10 % of P."""
    tr = res.trace
    ce = tr.graph.course_edges()
    if not len(ce):
        return 0.0
    lc, _ = tr.surface_lengths()
    line = tr.node_course_line[ce[:, 0]]
    same = line == tr.node_course_line[ce[:, 1]]
    n = int(line.max()) + 1
    mean = np.bincount(line[same], lc[same], minlength=n) / np.maximum(
        np.bincount(line[same], minlength=n), 1)
    return float((np.abs(mean[line[same]] / period - 1) <= 0.1).mean())


def run(factors: list[float], names: set[str] | None, full: bool) -> None:
    print(f"{'model':15} {'F':>4} {'start':5} {'E start':>9} {'E refined':>9} {'|∇β|10%':>7} "
          f"{'p5':>5} {'p50':>5} {'p95':>5} {'phase s':>7} {'ref s':>6} {'solves':>6}"
          + ("  | crs  rows  wal hel undone  S2 s" if full else ""))
    for name, rel, how in MODELS:
        if names and name not in names:
            continue
        mesh = model_mesh(rel, how)
        start, end, vtx = model_ends(mesh, how)
        h = harmonic_time(mesh, start, end, vtx)
        oc, ow = guidance_forms(mesh, h)
        lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
        nb = face_neighbours(mesh)
        cset = with_free_faces(ConstraintSet(), mesh.n_faces)
        for factor in factors:
            P = factor * float(np.median(lengths))
            wale = S2Form(mesh, compile_system(mesh, cset, "wale", P), ow, energy_weights(mesh))
            for unit in (False, True):
                t0 = time.perf_counter()
                psi = phase_wale(mesh, ow, P, **({} if unit else {"iterations": 12,
                                                                  "unit": False}))
                t_phase = time.perf_counter() - t0
                sigma0, _ = stripe_form(mesh, ow, psi, P)
                k = wale.optimise_rest(mesh, wale.integers_from(sigma0))
                sigma, e0, _ = wale.solve(k)
                mover = Mover(wale, k, sigma, e0)
                t0 = time.perf_counter()
                log = refine_indices(mover, np.ones(mesh.n_faces, dtype=bool), nb, 8)
                t_ref = time.perf_counter() - t0
                size = np.linalg.norm(form_vectors(mesh, mover.sigma), axis=1)
                p5, p50, p95 = np.percentile(size, [5, 50, 95])
                line = (f"{name:15} {factor:4.2g} {'unit' if unit else 'eig':5} {e0:9.4g} "
                        f"{mover.energy:9.4g} {100 * unit_share(mesh, mover.sigma):6.1f}% "
                        f"{p5:5.2f} {p50:5.2f} {p95:5.2f} {t_phase:7.2f} {t_ref:6.2f} "
                        f"{log.solves:6d}")
                if full and unit:
                    t0 = time.perf_counter()
                    res = plan_s2(mesh, oc, ow, None, P, P, time=h)
                    sec = time.perf_counter() - t0
                    st = edge_stats(res.trace.graph, P, P)
                    undone = any("refinement undone" in a for e in res.log for a in e.actions)
                    line += (f"  | {100 * st.course.within:4.1f} {100 * _row_share(res, P):5.1f} "
                             f"{100 * st.wale.within:4.1f} {res.helices_after:3d} "
                             f"{'yes' if undone else 'no':6} {sec:5.2f}")
                print(line, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, nargs="+", default=[1.0, 0.5],
                    help="periods as multiples of the median edge length (default 1 0.5)")
    ap.add_argument("--only", nargs="*", help="model names to run")
    ap.add_argument("--full", action="store_true", help="also run the whole plan_s2")
    args = ap.parse_args()
    run(args.factor, set(args.only) if args.only else None, args.full)


if __name__ == "__main__":
    main()
