"""Preview-picture time per plan (issue 16: ``knitgraph.png`` took 5.3 s at 100k faces).

Every picture ``plan`` writes is timed: ``stripes.png`` (``planner.export.render``),
``stripes_texture.png`` (``planner.export.obj``, a fixed 256² image) and ``knitgraph.png``
(``planner.knitgraph.render``), each the median of ``--repeat`` draws after one untimed
warm-up draw, in a fresh process, for the current code and, side by side in the same run, for
``--base REF`` (default ``main``, checked out with ``git worktree add --detach`` into a
temporary folder that is removed after).
Both wall-clock (``s``) and CPU seconds of the process (``cpu``, ``time.process_time``: less
swayed by other work on a shared machine; the drawing is single-threaded) are given, with
their ratios base / new. ``diff`` is the share of pixels whose colour differs between the two
pictures (any channel), ``diff>64`` the share differing by more than 64 in some channel.

Inputs: an open tube (``planner.mesh.generate.cylinder``, about three times as tall as round)
subdivided to each of ``--faces`` (default 1k, 10k, 100k); its stripe forms are the height and
the angle around (20 course and 12 wale stripes' worth); its knit graph is synthetic at the
matching size: one node per mesh vertex (denser than a real plan's graph: the most edges a
mesh of that size could carry), rings as closed course rows, wales straight up, every 97th
node an increase (the node its second wale reaches then a decrease) and every 50th row open
(so all three markers are drawn); each node's face is one of the two faces above its
vertex. Then the bundled sleeve
(``station/data/sleeve.obj``) planned with S2 at 4 mm as the garment suggests (``--no-sleeve``
skips it), with its real knit graph and relaxed node faces. Inputs are built once, with the
current code, and passed to both.

Run: ``.venv/bin/python -m benchmarks.render [--faces 1000 10000 100000] [--base main]
[--repeat 5] [--keep DIR]`` (``--keep`` leaves both codes' pictures in DIR to look at).
Numbers on a shared, loaded machine are pessimistic; compare the columns of one run.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PREVIEWS = ("stripes.png", "stripes_texture.png", "knitgraph.png")
COURSE_STRIPES, WALE_STRIPES = 20, 12


def tube_inputs(faces: int, path: Path) -> Path:
    """Save a tube of about ``faces`` faces, its textures and a synthetic knit graph."""
    import numpy as np

    from planner.export.stripes import face_texture
    from planner.knitgraph.graph import NONE
    from planner.mesh.generate import cylinder

    around = max(3, round((faces / 6) ** 0.5))  # rings ≈ 3 × around
    rings = max(2, round(faces / (2 * around)) + 1)
    height = 6.0
    mesh = cylinder(rings=rings, around=around, radius=1.0, height=height)
    v, (i, j) = mesh.vertices, mesh.edges.T
    angle = np.arctan2(v[:, 1], v[:, 0])
    sigma_c = v[j, 2] - v[i, 2]
    sigma_w = np.angle(np.exp(1j * (angle[j] - angle[i])))  # wrapped: closed mod 2π
    course = face_texture(mesh, sigma_c, height / COURSE_STRIPES)
    wale = face_texture(mesh, sigma_w, 2 * np.pi / WALE_STRIPES)
    n = rings * around
    ids = np.arange(n)
    ring, a = np.divmod(ids, around)
    row_out = ring * around + (a + 1) % around
    row_in = ring * around + (a - 1) % around
    open_rows = ring % 50 == 25
    row_out[open_rows & (a == around - 1)] = NONE
    row_in[open_rows & (a == 0)] = NONE
    col_out = np.full((n, 2), NONE)
    col_in = np.full((n, 2), NONE)
    col_out[:-around, 0] = ids[:-around] + around
    col_in[around:, 0] = ids[around:] - around
    inc = ids[(ids % 97 == 5) & (ring < rings - 1) & (a < around - 1)]
    col_out[inc, 1] = inc + around + 1
    col_in[inc + around + 1, 1] = inc
    node_faces = 2 * (np.minimum(ring, rings - 2) * around + a)  # the face (i0, i1, j1)
    np.savez(path, vertices=mesh.vertices, faces=mesh.faces, positions=v, row_in=row_in,
             row_out=row_out, col_in=col_in, col_out=col_out, node_faces=node_faces,
             **_texture_arrays(course, wale))
    return path


def sleeve_inputs(path: Path) -> Path:
    """Plan the bundled sleeve (no pictures) and save what its pictures are drawn from."""
    import numpy as np

    from planner.export.stripes import face_texture
    from planner.pipeline import PlanParams, plan_mesh
    from station.data import DEMO_MESH

    params = PlanParams(start=(0,), end=(1,), course_height=4.0, wale_width=4.0,
                        strategy="s2", render=False, verify=False)
    with tempfile.TemporaryDirectory() as tmp:
        res = plan_mesh(DEMO_MESH, params, tmp)
    mesh, forms, g = res.mesh, res.forms, res.graph
    faces = res.relaxed.node_faces if res.relaxed is not None else res.trace.node_faces
    root = int(mesh.loops[0].vertices[0])  # as the pipeline: the start loop's first vertex
    course = face_texture(mesh, forms.sigma_course, forms.period_course, root)
    wale = face_texture(mesh, forms.sigma_wale, forms.period_wale, root)
    np.savez(path, vertices=mesh.vertices, faces=mesh.faces, positions=g.positions,
             row_in=g.row_in, row_out=g.row_out, col_in=g.col_in, col_out=g.col_out,
             node_faces=faces, **_texture_arrays(course, wale))
    return path


def _texture_arrays(course, wale) -> dict:
    return {f"{name}_{key}": getattr(tex, key) for name, tex in (("course", course),
                                                                  ("wale", wale))
            for key in ("period", "corners", "k", "closure")}


def _draw(inputs: Path, out: Path, repeat: int) -> dict:
    """Median seconds of each preview with the code first on sys.path (worker process)."""
    import numpy as np
    from PIL import Image

    import planner
    from planner.export.obj import stripe_texture_image
    from planner.export.render import write_stripes_png
    from planner.export.stripes import FaceTexture
    from planner.knitgraph.graph import KnitGraph
    from planner.knitgraph.render import write_knitgraph_png
    from planner.mesh.record import build_mesh

    d = np.load(inputs)
    mesh = build_mesh(d["vertices"], d["faces"])
    tex = {name: FaceTexture(float(d[f"{name}_period"]), d[f"{name}_corners"],
                             d[f"{name}_k"], float(d[f"{name}_closure"]))
           for name in ("course", "wale")}
    graph = KnitGraph(d["positions"], d["row_in"], d["row_out"], d["col_in"], d["col_out"])
    draws = {
        "stripes.png": lambda p: write_stripes_png(p, mesh, tex["course"], tex["wale"]),
        "stripes_texture.png": lambda p: Image.fromarray(stripe_texture_image(), "RGB"
                                                         ).save(str(p)),
        "knitgraph.png": lambda p: write_knitgraph_png(graph, p, mesh=mesh,
                                                       node_faces=d["node_faces"]),
    }
    out.mkdir(parents=True, exist_ok=True)
    result = {"code": str(Path(planner.__file__).resolve().parents[1]), "faces": mesh.n_faces,
              "nodes": graph.n}
    for name, draw in draws.items():
        draw(out / name)  # warm-up, untimed: lazy imports and first-touch allocations
        wall, cpu = [], []
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            draw(out / name)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        result[name] = float(np.median(wall))
        result[name + ":cpu"] = float(np.median(cpu))
    return result


def _measure(code: Path, inputs: Path, out: Path, repeat: int) -> dict:
    run = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", str(inputs),
                          "--code", str(code), "--out", str(out), "--repeat", str(repeat)],
                         capture_output=True, text=True)
    if run.returncode:
        raise SystemExit(f"benchmark worker failed with {code}:\n{run.stderr}")
    res = json.loads(run.stdout.strip().splitlines()[-1])
    if Path(res["code"]) != code.resolve():  # the editable install must not shadow the code
        raise SystemExit(f"worker imported planner from {res['code']}, not {code}")
    return res


def pixel_difference(a: Path, b: Path) -> tuple[float, float]:
    """(share of pixels that differ, share that differ by > 64 in a channel); 1.0, 1.0 when
    the sizes differ."""
    import numpy as np
    from PIL import Image

    x = np.asarray(Image.open(a).convert("RGB"), dtype=int)
    y = np.asarray(Image.open(b).convert("RGB"), dtype=int)
    if x.shape != y.shape:
        return 1.0, 1.0
    d = np.abs(x - y).max(axis=2)
    return float((d > 0).mean()), float((d > 64).mean())


def base_checkout(ref: str, where: Path) -> Path:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                    str(where), ref], check=True)
    return where


def run(faces: list[int], ref: str, repeat: int, sleeve: bool, keep: Path | None) -> None:
    head = (f"{'case':10} {'faces':>7} {'nodes':>6} {'picture':20} {'new s':>7} {'base s':>7} "
            f"{'ratio':>6} | {'new cpu':>7} {'base cpu':>8} {'ratio':>6} | {'diff':>6} "
            f"{'diff>64':>7}")
    print(f"base: {ref}; medians of {repeat}")
    print(head)
    print("-" * len(head))
    tmp = Path(tempfile.mkdtemp(prefix="bench-render-"))
    base = tmp / "base"
    try:
        base_checkout(ref, base)
        cases = [(f"tube-{f // 1000}k" if f >= 1000 else f"tube-{f}", lambda p, f=f:
                  tube_inputs(f, p)) for f in faces]
        if sleeve:
            cases.append(("sleeve", sleeve_inputs))
        for name, make in cases:
            inputs = make(tmp / f"{name}.npz")
            new = _measure(ROOT, inputs, (keep or tmp) / name / "new", repeat)
            old = _measure(base, inputs, (keep or tmp) / name / "base", repeat)
            for pic in PREVIEWS:
                share, big = pixel_difference((keep or tmp) / name / "new" / pic,
                                              (keep or tmp) / name / "base" / pic)
                cpu, bcpu = new[pic + ":cpu"], old[pic + ":cpu"]
                print(f"{name:10} {new['faces']:7d} {new['nodes']:6d} {pic:20} "
                      f"{new[pic]:7.3f} {old[pic]:7.3f} {old[pic] / new[pic]:6.1f} | "
                      f"{cpu:7.3f} {bcpu:8.3f} {bcpu / max(cpu, 1e-9):6.1f} | "
                      f"{share:6.2%} {big:7.2%}", flush=True)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)],
                       check=False, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, nargs="*", default=[1000, 10_000, 100_000],
                    help="tube sizes in faces (default 1000 10000 100000)")
    ap.add_argument("--base", default="main", help="git ref of the code to compare (main)")
    ap.add_argument("--repeat", type=int, default=5, help="draws per picture (median; 5)")
    ap.add_argument("--no-sleeve", action="store_true", help="skip the bundled sleeve plan")
    ap.add_argument("--keep", type=Path, help="leave both codes' pictures in this folder")
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--code", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    sys.path.insert(0, str(args.code or ROOT))  # the code to time comes first
    if args.worker:
        print(json.dumps(_draw(args.worker, args.out, args.repeat)))
        return
    run(args.faces, args.base, args.repeat, not args.no_sleeve, args.keep)


if __name__ == "__main__":
    main()
