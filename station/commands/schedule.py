"""``knit-station schedule KNITGRAPH --out program.k``: knit graph -> V-bed knitout.

Stages, each reported on stderr: read the graph, schedule it for the machine profile (default
SWG091N2), check the program on the virtual bed, prove the fabric equals the graph, run it
through the peer machine model when its packages are installed (``planner.knitout.peer``; its
one-line verdict is the ``peer_check`` figure), write the knitout. The figures (stitches,
passes, transfers, max |rack|, seconds) go to stdout (``--json`` for a machine-readable line).
A graph that cannot be knit (helix, too wide, racking) exits 3 with the row named; nothing is
written then.
"""

from __future__ import annotations

import argparse
import json
import time

from planner.params import FINISHES
from station import exit_codes

NAME = "schedule"
HELP = "schedule a knit graph (10-column text) into V-bed knitout"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("knitgraph", metavar="KNITGRAPH", help="knit graph text file")
    parser.add_argument("--out", "-o", required=True, metavar="FILE",
                        help="knitout file to write (e.g. program.k)")
    parser.add_argument("--profile", metavar="FILE",
                        help="machine profile TOML (default: the built-in SWG091N2)")
    parser.add_argument("--finish", choices=FINISHES, default="bind-off",
                        help="how the last courses are secured (default bind-off)")
    parser.add_argument("--no-check", action="store_true",
                        help="skip the virtual-bed check, the fidelity proof and the peer check")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")


def run(args: argparse.Namespace) -> int:
    from planner.knitgraph import read_knitgraph
    from planner.knitout.peer import peer_available, peer_check
    from planner.knitout.writer import knitout_text, write_knitout
    from planner.profile import load_profile
    from planner.progress import StderrProgress
    from planner.schedule import schedule_knitgraph
    from planner.schedule.fidelity import check_program, prove_fidelity

    progress = StderrProgress()
    progress("read", None, args.knitgraph)
    graph = read_knitgraph(args.knitgraph)
    profile = load_profile(args.profile)
    result = schedule_knitgraph(graph, profile, finish=args.finish, progress=progress)
    figures = result.figures()
    if not args.no_check:
        t0 = time.perf_counter()
        fabric = check_program(result.program, profile, source=args.out, progress=progress)
        report = prove_fidelity(graph, result.program, profile, fabric=fabric, source=args.out,
                                progress=progress)
        figures["check_seconds"] = round(time.perf_counter() - t0, 4)
        figures["fidelity"] = (f"{report.wale_links} wale and {report.course_links} course "
                               "links as in the graph")
        if peer_available():
            progress("peer_check", None, "the peer machine model runs the program")
            figures["peer_check"] = peer_check(knitout_text(result.program), profile).summary()
    progress("write", None, args.out)
    write_knitout(result.program, args.out)
    progress.flush()
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key}: {value}")
    return exit_codes.OK
