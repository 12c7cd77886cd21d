"""``knit-station worker``: run the queue unattended (plan, transfer, knit, next).

One worker per data root. At start-up, jobs a crashed worker left mid-stage become
``interrupted`` and the queue is paused until the operator resumes it (``queue resume``), unless
``--unattended`` (which resumes it; interrupted jobs still wait for ``queue retry``). SIGTERM or
SIGINT stop it cleanly at the next safe point. ``--once`` returns when nothing is left to run.

Exit codes: 0 stopped with every job it took done; 1 a job failed; 4 the queue was paused by a
machine or link problem; 130 stopped by a signal.
"""

from __future__ import annotations

import argparse

from planner.progress import StderrProgress
from station import exit_codes
from station.config import StationConfig, add_config_arguments, config_from_args
from station.queue import JobQueue
from station.session_link import open_machine
from station.stages import plan_job
from station.worker import Worker, WorkerOptions, WorkerSummary, install_signal_handlers

NAME = "worker"
HELP = "run the job queue unattended: plan, transfer, knit (stops cleanly on SIGTERM)"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("--port", metavar="URL",
                        help="machine port (overrides machine.port; 'sim' = bundled simulator)")
    parser.add_argument("--unattended", action="store_true",
                        help="resume the queue at start-up even after a crash")
    parser.add_argument("--once", action="store_true",
                        help="exit when no job is left to run (or the queue is paused)")
    parser.add_argument("--verbose", action="store_true", help="print stage progress on stderr")


def make_worker(cfg: StationConfig, queue: JobQueue, *, unattended: bool = False,
                once: bool = False, progress=None, runner=None) -> Worker:
    """The production worker for ``cfg``: the real planner and the configured machine
    (``runner``: how the planning child runs; default a ``ProcessPlanRunner``)."""
    options = WorkerOptions(transfer_retries=cfg.transfer_retries,
                            poll_seconds=cfg.poll_seconds, idle_timeout=cfg.idle_timeout,
                            unattended=unattended, exit_when_empty=once)
    kw = {"progress": progress} if progress is not None else {}
    if runner is not None:
        kw["runner"] = runner
    return Worker(queue, plan=plan_job, connect=lambda: open_machine(cfg), options=options, **kw)


def exit_code(summary: WorkerSummary) -> int:
    if summary.signalled:
        return exit_codes.INTERRUPTED
    if summary.failed and summary.paused:
        return exit_codes.MACHINE
    return exit_codes.FAILURE if summary.failed else exit_codes.OK


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    with JobQueue(cfg.data_root) as queue:
        worker = make_worker(cfg, queue, unattended=args.unattended, once=args.once,
                             progress=StderrProgress() if args.verbose else None)
        install_signal_handlers(worker)
        summary = worker.run()
    print(f"worker stopped ({summary.stopped}): {len(summary.done)} done, "
          f"{len(summary.failed)} failed, {len(summary.recovered)} interrupted at start-up"
          + (f"; queue paused: {summary.paused}" if summary.paused else ""))
    return exit_code(summary)
