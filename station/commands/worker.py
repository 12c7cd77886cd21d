"""``knit-station worker``: run the queue unattended (plan, transfer, knit, next).

One worker per data root on the SQLite queue; on a shared PostgreSQL queue (``--queue``) one
per station name (``--station NAME``, default the host name; a name held by another live
worker is refused, exit 3), each claiming the jobs it fits. At start-up, a job a crashed
worker left sending or knitting is settled by asking the machine (done, followed to its end,
sent again, or interrupted at the course the machine reports; see ``station.reconcile``); any
other job it left mid-stage, or one the machine cannot be asked about, becomes
``interrupted`` and the queue is paused until the operator resumes it (``queue resume``), unless
``--unattended`` (which resumes it; interrupted jobs still wait for ``queue retry``). SIGTERM or
SIGINT stop it cleanly at the next safe point. ``--once`` returns when nothing is left to run.

Exit codes: 0 stopped with every job it took done; 1 a job failed; 3 bad input (a bad queue
URL or station name, a newer or foreign queue database); 4 the queue was paused by a machine
or link problem, or the queue database cannot be reached; 130 stopped by a signal.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from station import exit_codes
from station.config import (
    StationConfig,
    add_config_arguments,
    add_queue_argument,
    config_from_args,
)

if TYPE_CHECKING:
    from station.queue import JobQueue
    from station.worker import Worker, WorkerSummary

NAME = "worker"
HELP = "run the job queue unattended: plan, transfer, knit (stops cleanly on SIGTERM)"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    add_queue_argument(parser)
    parser.add_argument("--station", metavar="NAME",
                        help="this station's name in the shop (default: worker.station or the "
                             "host name); refused while another live worker has it")
    parser.add_argument("--port", metavar="URL",
                        help="machine port (overrides machine.port; 'sim' = bundled simulator, "
                             "drive:///media/usb = export to a USB stick)")
    parser.add_argument("--unattended", action="store_true",
                        help="resume the queue at start-up even after a crash")
    parser.add_argument("--once", action="store_true",
                        help="exit when no job is left to run (or the queue is paused)")
    parser.add_argument("--verbose", action="store_true", help="print stage progress on stderr")


def make_worker(cfg: StationConfig, queue: JobQueue, *, unattended: bool = False,
                once: bool = False, progress=None, runner=None) -> Worker:
    """The production worker for ``cfg``: the real planner and the configured machine
    (``runner``: how the planning child runs; default a ``ProcessPlanRunner``)."""
    import os
    import socket

    from planner.profile import load_profile
    from station.queue import StationInfo
    from station.session_link import open_machine
    from station.stages import plan_job
    from station.worker import Worker, WorkerOptions

    profile = load_profile(cfg.profile_path)
    station = StationInfo(name=cfg.station_name, host=socket.gethostname(), pid=os.getpid(),
                          machine=cfg.machine_port, gauge=profile.gauge,
                          needles=profile.needles, carriers=len(profile.carriers),
                          lease=cfg.lease)

    options = WorkerOptions(transfer_retries=cfg.transfer_retries,
                            poll_seconds=cfg.poll_seconds, idle_timeout=cfg.idle_timeout,
                            unattended=unattended, exit_when_empty=once)
    kw = {"progress": progress} if progress is not None else {}
    if runner is not None:
        kw["runner"] = runner
    return Worker(queue, plan=plan_job, connect=lambda: open_machine(cfg), options=options,
                  station=station, **kw)


def exit_code(summary: WorkerSummary) -> int:
    if summary.signalled:
        return exit_codes.INTERRUPTED
    if summary.paused_by_worker:  # a fault paused the queue: jobs wait for the operator
        return exit_codes.MACHINE
    return exit_codes.FAILURE if summary.failed else exit_codes.OK


def run(args: argparse.Namespace) -> int:
    from planner.progress import StderrProgress
    from station.queue import open_queue
    from station.worker import install_signal_handlers

    cfg = config_from_args(args)
    progress = StderrProgress() if args.verbose else None
    with open_queue(cfg) as queue:
        worker = make_worker(cfg, queue, unattended=args.unattended, once=args.once,
                             progress=progress)
        install_signal_handlers(worker)
        summary = worker.run()
    if progress is not None:
        progress.flush()
    print(f"worker stopped ({summary.stopped}): {len(summary.done)} done, "
          + (f"{len(summary.exported)} exported to the stick, " if summary.exported else "")
          + f"{len(summary.failed)} failed, {len(summary.recovered)} interrupted at start-up"
          + (f"; queue paused: {summary.paused}" if summary.paused else ""))
    return exit_code(summary)
