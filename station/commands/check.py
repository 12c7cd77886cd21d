"""``knit-station check KNITGRAPH``: the knittability check and helix report of a knit graph.

Exit 0 when the graph is knittable; 3 (bad input) with the report on stdout otherwise. A file
that does not follow the 10-column layout is refused with the line named (also exit 3).
"""

from __future__ import annotations

import argparse
import json

from station import exit_codes

NAME = "check"
HELP = "check that a knit graph (10-column text) is knittable and helix-free"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("knitgraph", metavar="KNITGRAPH", help="knit graph text file")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--limit", type=int, default=20,
                        help="problems to list in the text report (default 20)")


def run(args: argparse.Namespace) -> int:
    from planner.knitgraph import read_knitgraph
    from planner.knitgraph.check import check_knitgraph

    graph = read_knitgraph(args.knitgraph)
    report = check_knitgraph(graph)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print("\n".join(report.lines(limit=args.limit)))
    return exit_codes.OK if report.ok else exit_codes.BAD_INPUT
