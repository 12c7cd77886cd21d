"""``knit-station plan MESH --start L --end L|--end-vertex V[,V]|--end-tips --course-height MM
--wale-width MM [--strategy s1 --auto-pair] --out DIR``: plan a mesh into stripe forms, a knit
graph and a knitout program.

Writes ``DIR/forms.npz``, ``DIR/report.json``, ``DIR/stripes.obj`` (+ ``.mtl`` and texture),
``DIR/stripes.png`` and, when traced and scheduled, ``DIR/knitgraph.txt``, ``knitgraph.png`` and
``program.k``. The knit graph's positions are relaxed (each node slid along its row for even
stitch spacing, ``planner.trace.relax``) unless ``--no-relax`` writes the raw level-set ones.
Progress per stage goes to stderr; the last stdout line names the folder.
Loop ids come from ``knit-station mesh MESH``.
"""

from __future__ import annotations

import argparse
import sys

from planner.params import DEFAULT_TIME, PAIR_SOURCES, STRATEGIES, TIME_FUNCTIONS
from station import exit_codes

NAME = "plan"
PREVIEWS = ("stripes.png", "knitgraph.png")  # pictures to look at (the rest is data)
HELP = "plan a mesh: stripe forms, pictures, knit graph and program (see `mesh` for loop ids)"


def loop_list(text: str) -> tuple[int, ...]:
    """``"0,2"`` → ``(0, 2)``."""
    try:
        ids = tuple(int(t) for t in text.split(",") if t.strip() != "")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of loop ids (e.g. 0 or 0,2)") from None
    if not ids or any(i < 0 for i in ids):
        raise argparse.ArgumentTypeError(f"{text!r}: give loop ids ≥ 0, e.g. 0 or 0,2")
    return ids


def positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v


def vertex_list(text: str) -> tuple[int, ...]:
    """``"12"`` → ``(12,)``, ``"12,40"`` → ``(12, 40)``."""
    try:
        ids = tuple(int(t) for t in text.split(",") if t.strip() != "")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a vertex id or a comma-separated list of them (e.g. 12,40)"
        ) from None
    if not ids or any(i < 0 for i in ids):
        raise argparse.ArgumentTypeError(f"{text!r}: vertex ids are whole numbers ≥ 0")
    return ids


def end_vertex_params(args: argparse.Namespace) -> dict:
    """PlanParams keywords for ``--end-vertex`` / ``--end-tips`` (one vertex stays end_vertex,
    as job records and report.json have always held it)."""
    vs = getattr(args, "end_vertex", None) or ()
    return {"end_vertex": vs[0] if len(vs) == 1 else None,
            "end_vertices": tuple(vs) if len(vs) > 1 else (),
            "end_tips": bool(getattr(args, "end_tips", False))}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("mesh", metavar="MESH", help="OBJ, PLY, STL or OFF file (millimetres)")
    parser.add_argument("--start", type=loop_list, required=True, metavar="LOOP[,LOOP]",
                        help="boundary loop(s) where knitting starts (time 0)")
    end = parser.add_mutually_exclusive_group(required=True)
    end.add_argument("--end", type=loop_list, metavar="LOOP[,LOOP]",
                     help="boundary loop(s) where knitting ends (time 1)")
    end.add_argument("--end-vertex", type=vertex_list, metavar="V[,V]",
                     help="the vertex (or vertices, e.g. fingertips) where knitting ends, for "
                          "a mesh with one opening")
    end.add_argument("--end-tips", action="store_true",
                     help="end at every protrusion tip, found from the start loop "
                          "(planner.ends; the vertices go to report.json extra.end_vertices)")
    parser.add_argument("--course-height", type=positive, required=True, metavar="MM",
                        help="row spacing of the knit graph (course period P_c); each row is "
                             "knit as 2 machine courses, so one machine course is P_c/2 "
                             "(report.json: courses.machine_course_height)")
    parser.add_argument("--wale-width", type=positive, required=True, metavar="MM",
                        help="column spacing of the knit graph (wale period P_w, one stitch)")
    parser.add_argument("--constraints", metavar="FILE", help="constraints file (TOML)")
    parser.add_argument("--scale", type=positive, default=1.0, metavar="S",
                        help="multiply mesh coordinates by S to get millimetres (default 1)")
    parser.add_argument("--strategy", choices=STRATEGIES, default="s1",
                        help="s1: given singular faces, solved exactly (default); s2: "
                             "irregularities placed by the solver")
    parser.add_argument("--auto-pair", action="store_true",
                        help="with --strategy s1: take singular faces from --pair-source, pair "
                             "them on the Reeb graph of the time function and join each pair "
                             "by a level-set constraint (pairs in report.json extra.auto_pair)")
    parser.add_argument("--pair-source", choices=PAIR_SOURCES, default="s2",
                        help="where --auto-pair finds singular faces: s2 (helix-free S2 "
                             "solve, default) or knoppel (its start only, faster)")
    parser.add_argument("--profile", metavar="FILE",
                        help="machine profile (TOML) for scheduling (default SWG091N2)")
    parser.add_argument("--time", choices=TIME_FUNCTIONS, default=DEFAULT_TIME,
                        help="time function the rows follow: harmonic (the paper's), "
                             "distance (geodesic distance from the start: rows evenly spaced, "
                             "more decreases; planner.timefunction) or auto (default: "
                             "harmonic, and where fewer than 90 %% of its course or wale edges "
                             "are within 10 %% of their length also distance, keeping the more "
                             "even; report.json extra.time_auto)")
    parser.add_argument("--no-render", action="store_true", help="skip the PNG pictures")
    parser.add_argument("--no-relax", action="store_true",
                        help="write the raw level-set node positions instead of the relaxed "
                             "ones (each node slid along its row for even stitch spacing)")
    parser.add_argument("--no-verify", action="store_true",
                        help="skip the virtual-bed check, the fidelity proof and the peer check of "
                             "program.k")
    parser.add_argument("--forms-only", action="store_true",
                        help="stop after the stripe forms (no scheduling; with --time auto, the "
                             "default, the candidates are still traced to choose between them)")
    parser.add_argument("--s1-deadline", type=positive, default=10.0, metavar="SECONDS",
                        help="seconds of S1 integer search per form (default 10); past it the "
                             "best point found is used and reported as not proven optimal, with "
                             "its gap (report.json forms.*.solver)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")


def run(args: argparse.Namespace) -> int:
    from planner.mesh.size import period_warnings
    from planner.pipeline import PlanParams, plan_mesh
    from planner.progress import StderrProgress

    params = PlanParams(start=args.start, end=args.end or (), **end_vertex_params(args),
                        course_height=args.course_height, wale_width=args.wale_width,
                        constraints=args.constraints, scale=args.scale, strategy=args.strategy,
                        auto_pair=args.auto_pair, pair_source=args.pair_source,
                        profile=args.profile, render=not args.no_render,
                        knit=not args.forms_only, relax=not args.no_relax,
                        verify=not args.no_verify, time=args.time,
                        s1_deadline=args.s1_deadline)
    progress = StderrProgress()
    result = plan_mesh(args.mesh, params, args.out, progress)
    progress.flush()
    r = result.report
    rows = result.check.rows if result.check is not None else None
    for warning in period_warnings(result.mesh, params.course_height, params.wale_width, rows):
        print(f"knit-station: warning: {warning}", file=sys.stderr)
    for form, fr in r.forms.items():
        print(f"{form}: objective {fr.objective:.6g}, {fr.integers} integers, "
              f"{len(fr.singular_faces)} singular faces, max residual {fr.max_residual:.2e}"
              + ("" if fr.optimal else " (not proven optimal)"))
        if not fr.optimal and fr.solver.get("note"):
            print(f"{form}: {fr.solver['note']}")
    pairs = r.extra.get("auto_pair")
    if pairs is not None:
        print(f"auto-pair ({pairs['source']}): {len(pairs['pairs'])} course pairs, "
              f"{len(pairs['level_sets'])} level-set joins")
    if result.check is not None:
        print(result.check.lines(limit=0)[0])
    for stage, why in r.skipped.items():
        print(f"skipped {stage}: {why}")
    names = sorted(p.name for p in result.artefacts.values())
    previews = [n for n in names if n in PREVIEWS]
    print(f"wrote {', '.join(n for n in names if n not in PREVIEWS)} to {args.out}"
          + (f"; previews: {', '.join(previews)}" if previews else ""))
    return exit_codes.OK
