"""``knit-station demo [--out DIR]``: plan the bundled sleeve, encode it, knit it on the bundled
simulator and print a summary (stitches, courses, seconds, where the files are).

Runs through the product's own path (queue, worker, planner in a child process, .dat codec,
machine session, simulator) in a data root of its own: ``--out DIR``, default
``<data root>/demo/<UTC time>``. Exit 0 when the simulator reports the job finished; 3 for bad
input, 4 for a machine or link fault, 1 otherwise.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from station import exit_codes
from station.config import add_config_arguments, config_from_args
from station.data import DEMO_MESH

NAME = "demo"
HELP = "plan, encode and knit the bundled sleeve on the simulator; print a summary"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("--out", metavar="DIR", type=Path,
                        help="data root for the demo (default <data root>/demo/<time>)")
    parser.add_argument("--mesh", metavar="MESH", type=Path, default=DEMO_MESH,
                        help="another mesh to knit (start loop 0, end loop 1)")
    parser.add_argument("--sim-speed", type=float, default=0.0, metavar="PASSES",
                        help="simulator passes per second (default 0 = as fast as it can)")
    parser.add_argument("--quiet", action="store_true", help="no stage progress on stderr")


def run(args: argparse.Namespace) -> int:
    from planner.progress import StderrProgress
    from station.demo import DEMO_PARAMS, run_demo

    out = args.out
    if out is None:
        out = config_from_args(args).data_root / "demo" / time.strftime("%Y%m%dT%H%M%SZ",
                                                                        time.gmtime())
    progress = None if args.quiet else StderrProgress()
    kw = {"progress": progress} if progress is not None else {}
    s = run_demo(out, mesh=args.mesh, params=DEMO_PARAMS, sim_speed=args.sim_speed, **kw)
    if progress is not None:
        progress.flush()
    print(f"knitted job {s.job_id} on the bundled simulator: {s.stitches} stitches, "
          f"{s.courses} courses, {s.passes} carriage passes")
    print(f"seconds: planning {s.plan_seconds:.2f}, knitting {s.knit_seconds:.2f}, "
          f"total {s.total_seconds:.2f}")
    print(f"files in {s.folder}:")
    for role, path in sorted(s.files.items()):
        print(f"  {role:<16} {path.name}")
    return exit_codes.OK
