"""``knit-station ui`` (also ``knit-station`` alone): the Textual operator UI.

Keys: 1 machine, 2 queue, 3 planner, 4 log, 5 shop (every station on the queue); on the
machine screen w starts a worker inside the
UI (unless ``knit-station worker`` already runs on this data root, whose status it then shows),
s stops it, p pauses or resumes the queue; ctrl+q quits.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from station import exit_codes
from station.commands.worker import make_worker
from station.config import (
    StationConfig,
    add_config_arguments,
    add_queue_argument,
    config_from_args,
)

# the planning child's stdout/stderr, in its job folder: the UI's terminal is the screen
PLAN_OUTPUT = "planner-output.log"

NAME = "ui"
HELP = "the operator UI (machine, queue, planner, log); the default with no command"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    add_queue_argument(parser)
    parser.add_argument("--port", metavar="URL",
                        help="machine port (overrides machine.port; 'sim' = bundled simulator)")
    parser.add_argument("--worker", action="store_true",
                        help="start the embedded worker at once")
    parser.add_argument("--browse", metavar="DIR", type=Path,
                        help="folder the file pickers open in (default: the current folder)")


def build_app(cfg: StationConfig, *, browse_root: Path | None = None,
              start_worker: bool = False):
    """The app as ``knit-station ui`` runs it: the production worker (planning in a child
    process whose output goes to the job folder) and the real planner for the planner
    screen. The end-to-end tests build it here too."""
    from station.stages import ProcessPlanRunner, plan_folder
    from station.tui.app import KnitStationApp  # Textual loads only for the UI

    def factory(queue):
        return make_worker(cfg, queue, runner=ProcessPlanRunner(output=PLAN_OUTPUT))

    return KnitStationApp(cfg, worker_factory=factory, plan_run=plan_folder,
                          browse_root=browse_root, start_worker=start_worker)


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    build_app(cfg, browse_root=args.browse, start_worker=args.worker).run()
    return exit_codes.OK
