"""Tracing, knittability-check and row-relaxation time per model (issue 3: S2 re-traces and
checks every iteration; the pipeline relaxes the final trace).

For every open mesh of ``benchmarks.knitgraph.MODELS`` and every period factor F (P = F × the
median edge length), S2 (``plan_s2`` with ``--iterations`` helix iterations, default 0: the
Knöppel start after wale refinement) gives one pair of stripe forms; they are saved, then
``trace_knitgraph``, ``check_knitgraph`` and ``relax_rows`` (``planner.trace.relax``, unless
``--no-relax``) are timed on them (median of ``--repeat`` runs, in a fresh process). With
``--base DIR`` (a checkout of earlier code, e.g. ``git worktree add /tmp/base <commit>``) the
same forms are also timed with that code, side by side, with the ratios base / current (trace +
check, and relax), whether the results are the same (a hash of knitgraph.txt, the check
report and the relaxed embedding's arrays) and, where they are not, the largest difference of
the relaxed node positions (``Δpos``, model units, 0 when identical; ``-`` without relax).

Run: ``.venv/bin/python -m benchmarks.trace [--factor 1 0.5] [--only sock bunny]
[--base /tmp/base] [--repeat 5] [--no-relax]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _forms(name: str, factor: float, iterations: int, out: Path) -> Path:
    """S2's forms for one model and factor, saved as .npz (current code)."""
    import numpy as np

    from benchmarks.knitgraph import MODELS, SHARED, model_ends, model_mesh
    from planner.guidance import guidance_forms
    from planner.s2 import plan_s2
    from planner.timefunction import harmonic_time

    rel, how = next((r, h) for n, r, h in MODELS if n == name)
    mesh = model_mesh(rel, how)
    start, end, vtx = model_ends(mesh, how)
    h = harmonic_time(mesh, start, end, vtx)
    oc, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    P = factor * float(np.median(lengths))
    res = plan_s2(mesh, oc, ow, None, P, P, time=h, max_iterations=iterations)
    path = out / f"{name}-{factor}.npz"
    np.savez(path, mesh=str(SHARED / rel), sigma_c=res.sigma_c, sigma_w=res.sigma_w,
             period=P, time=h)
    return path


def _time(forms: Path, repeat: int, relax: bool, dump: Path | None = None) -> dict:
    """Median trace, check and relax seconds on saved forms, with the code first on sys.path;
    the relaxed positions are saved to ``dump`` (.npy) when given."""
    import numpy as np

    from planner.knitgraph.check import check_knitgraph
    from planner.knitgraph.textio import format_knitgraph
    from planner.mesh.load import load_mesh
    from planner.trace import trace_knitgraph

    d = np.load(forms)
    mesh = load_mesh(str(d["mesh"]))
    P = float(d["period"])
    tt, tc, tr_ = [], [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        tr = trace_knitgraph(mesh, d["sigma_c"], d["sigma_w"], P, P, time=d["time"])
        t1 = time.perf_counter()
        rep = check_knitgraph(tr.graph, tr.row_ends)
        tc.append(time.perf_counter() - t1)
        tt.append(t1 - t0)
    digest = hashlib.sha256(format_knitgraph(tr.graph).encode())
    digest.update(json.dumps(rep.to_dict()).encode())
    if relax:
        from planner.trace.relax import relax_rows

        for _ in range(repeat):
            t0 = time.perf_counter()
            rx = relax_rows(mesh, tr, P, P)
            tr_.append(time.perf_counter() - t0)
        for a in (rx.positions, rx.node_faces, rx.node_bary, rx.course_arc, rx.slide,
                  rx.course_surface):
            digest.update(np.ascontiguousarray(a).tobytes())
        if dump is not None:
            np.save(dump, rx.positions)
        digest.update(json.dumps([rx.rows_moved, rx.nodes_moved, list(rx.passes),
                                  rx.surface]).encode())
    return {"trace": float(np.median(tt)), "check": float(np.median(tc)),
            "relax": float(np.median(tr_)) if relax else float("nan"), "nodes": tr.graph.n,
            "helices": len(rep.helices), "hash": digest.hexdigest()[:12]}


def _measure(code: Path, forms: Path, repeat: int, relax: bool, dump: Path | None = None
             ) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", str(forms),
                          "--code", str(code), "--repeat", str(repeat)]
                         + ([] if relax else ["--no-relax"])
                         + ([] if dump is None else ["--dump", str(dump)]),
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _largest_difference(a: Path, b: Path) -> str:
    """Largest |Δ| between two saved position arrays ('shape' when the node counts differ)."""
    import numpy as np

    pa, pb = np.load(a), np.load(b)
    return f"{float(np.abs(pa - pb).max(initial=0.0)):.2g}" if pa.shape == pb.shape else "shape"


def run(factors: list[float], names: set[str] | None, base: Path | None, repeat: int,
        iterations: int, relax: bool = True) -> None:
    from benchmarks.knitgraph import MODELS

    head = (f"{'model':16} {'F':>4} {'nodes':>6} {'hel':>3} {'trace':>7} {'check':>7} "
            f"{'total':>7} {'relax':>7}")
    if base:
        head += (f" | {'base tr':>7} {'base ch':>7} {'total':>7} {'relax':>7} {'ratio':>6} "
                 f"{'rx rat':>6} same {'Δpos':>8}")
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for factor in factors:
            for name, _, _ in MODELS:
                if names and name not in names:
                    continue
                forms = _forms(name, factor, iterations, Path(tmp))
                dumps = (forms.with_suffix(".cur.npy"), forms.with_suffix(".base.npy"))
                cur = _measure(ROOT, forms, repeat, relax, dumps[0] if base else None)
                tot = cur["trace"] + cur["check"]
                line = (f"{name:16} {factor:4.2g} {cur['nodes']:6d} {cur['helices']:3d} "
                        f"{cur['trace']:7.3f} {cur['check']:7.3f} {tot:7.3f} "
                        f"{cur['relax']:7.3f}")
                if base:
                    old = _measure(base, forms, repeat, relax, dumps[1])
                    btot = old["trace"] + old["check"]
                    line += (f" | {old['trace']:7.3f} {old['check']:7.3f} {btot:7.3f} "
                             f"{old['relax']:7.3f} {btot / tot:6.2f} "
                             f"{old['relax'] / cur['relax']:6.2f} "
                             f"{'yes' if old['hash'] == cur['hash'] else 'NO':4} "
                             f"{_largest_difference(*dumps) if relax else '-':>8}")
                print(line, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, nargs="*", default=[1.0, 0.5],
                    help="periods as multiples of the median edge length (default 1 0.5)")
    ap.add_argument("--only", nargs="*", help="model names to run")
    ap.add_argument("--base", type=Path, help="a checkout of earlier code to time side by side")
    ap.add_argument("--repeat", type=int, default=5, help="runs per model (median; default 5)")
    ap.add_argument("--iterations", type=int, default=0,
                    help="S2 helix iterations before the forms are taken (default 0)")
    ap.add_argument("--no-relax", action="store_true", help="time trace and check only")
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--code", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--dump", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    sys.path.insert(0, str(args.code or ROOT))  # the code to time comes first
    if args.worker:
        print(json.dumps(_time(args.worker, args.repeat, not args.no_relax, args.dump)))
        return
    run(args.factor, set(args.only) if args.only else None, args.base, args.repeat,
        args.iterations, not args.no_relax)


if __name__ == "__main__":
    main()
