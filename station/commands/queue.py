"""``knit-station queue ACTION``: the persistent job queue from the command line.

Actions: ``add MESH`` (copies the mesh into a new job folder), ``list`` (``--json`` for
scripts), ``show JOB`` (state history), ``cancel JOB``, ``retry JOB [--from-course N]
[--replan]``, ``move JOB --by N``, ``priority JOB N``, ``copies JOB N``, ``pause``, ``resume``.
Exit codes: 0 done, 3 bad input (no such job, an action the job's state does not allow, a bad
name or mesh path), 1 anything unexpected. A running worker notices every change.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict

from planner.pipeline import PAIR_SOURCES, STRATEGIES, PlanParams
from station import exit_codes
from station.commands.plan import end_vertex_params, loop_list, positive, vertex_list
from station.config import add_config_arguments, config_from_args
from station.jobs import Job
from station.queue import JobQueue

NAME = "queue"
HELP = "add, list, cancel, retry, reorder jobs; pause or resume the queue"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_plan_arguments(p: argparse.ArgumentParser) -> None:
    """The planning flags of a job (the same names and checks as ``knit-station plan``)."""
    p.add_argument("--start", type=loop_list, default=(0,), metavar="LOOP[,LOOP]",
                   help="boundary loop id(s) where knitting starts (default 0)")
    end = p.add_mutually_exclusive_group()
    end.add_argument("--end", type=loop_list, metavar="LOOP[,LOOP]",
                     help="boundary loop id(s) where knitting ends (default 1)")
    end.add_argument("--end-vertex", type=vertex_list, metavar="V[,V]",
                     help="end at one vertex (a cap) or several (fingertips)")
    end.add_argument("--end-tips", action="store_true",
                     help="end at every protrusion tip (as knit-station plan --end-tips)")
    p.add_argument("--course-height", type=positive, default=4.0, metavar="MM",
                   help="course height in mm (default 4)")
    p.add_argument("--wale-width", type=positive, default=4.0, metavar="MM",
                   help="wale width in mm (default 4)")
    p.add_argument("--scale", type=positive, default=1.0, metavar="S",
                   help="multiply mesh coordinates by S to get mm (default 1)")
    p.add_argument("--constraints", metavar="FILE", help="constraints file (copied into the job)")
    p.add_argument("--strategy", choices=STRATEGIES, default="s1", help="planner strategy")
    p.add_argument("--auto-pair", action="store_true",
                   help="with --strategy s1: take singular faces from --pair-source and pair "
                        "them automatically (as knit-station plan --auto-pair)")
    p.add_argument("--pair-source", choices=PAIR_SOURCES, default="s2",
                   help="where --auto-pair finds singular faces: s2 (helix-free S2 first) or "
                        "knoppel (default s2)")
    p.add_argument("--no-verify", action="store_true",
                   help="skip the virtual-bed check and the fidelity proof (said in the job "
                        "history)")


def params_from_args(args: argparse.Namespace) -> PlanParams:
    vertex_end = args.end_vertex is not None or args.end_tips
    end = args.end if args.end is not None else (() if vertex_end else (1,))
    return PlanParams(start=args.start, end=end, **end_vertex_params(args),
                      course_height=args.course_height, wale_width=args.wale_width,
                      scale=args.scale, constraints=args.constraints, strategy=args.strategy,
                      auto_pair=args.auto_pair, pair_source=args.pair_source,
                      verify=not args.no_verify)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    p = sub.add_parser("add", help="queue a mesh as a new job")
    p.add_argument("mesh", metavar="MESH", help="OBJ, PLY, STL or OFF file (copied into the job)")
    p.add_argument("--name", help="job name (letters, digits, - _ .; default: the file's stem)")
    p.add_argument("--profile", metavar="TOML", help="machine profile (copied into the job)")
    p.add_argument("--copies", type=int, default=1, metavar="N", help="knit N copies")
    p.add_argument("--priority", type=int, default=0, metavar="P", help="higher runs first")
    add_plan_arguments(p)
    p = sub.add_parser("list", help="list jobs in queue order")
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p = sub.add_parser("show", help="a job and its state history")
    p.add_argument("job", type=int, metavar="JOB")
    p = sub.add_parser("cancel", help="cancel a job (a running one stops at the next course)")
    p.add_argument("job", type=int, metavar="JOB")
    p = sub.add_parser("retry", help="put a failed, cancelled or interrupted job back in line")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("--from-course", type=int, metavar="N",
                   help="restart knitting at course N (keeps the planned .dat)")
    p.add_argument("--replan", action="store_true", help="plan the job again from its mesh")
    p = sub.add_parser("move", help="move a job up (negative) or down in the queue")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("--by", type=int, required=True, metavar="N")
    p = sub.add_parser("priority", help="set a job's priority (higher runs first)")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("value", type=int, metavar="P")
    p = sub.add_parser("copies", help="set how many copies of a job to knit")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("value", type=int, metavar="N")
    p = sub.add_parser("pause", help="stop taking new jobs (the current one finishes)")
    p.add_argument("--reason", default="paused by the operator")
    sub.add_parser("resume", help="take jobs again")


def _line(job: Job) -> str:
    course = f"{job.last_course}/{job.total_courses}" if job.total_courses else "-"
    return (f"{job.id:5d}  {job.name[:24]:<24} {job.state.value:<12} {job.priority:4d}  "
            f"{job.copies_done}/{job.copies:<3} {course:>9}  {job.reason}")


def _stamp(t: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(t))


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(args)
    with JobQueue(cfg.data_root) as q:
        a = args.action
        if a == "add":
            job = q.add(args.mesh, name=args.name, params=params_from_args(args),
                        profile=args.profile, copies=args.copies, priority=args.priority)
            print(f"queued job {job.id} {job.name} in {q.folder(job)}")
        elif a == "list":
            jobs = q.jobs()
            if args.json:
                print(json.dumps({"paused": q.paused, "pause_reason": q.pause_reason,
                                  "jobs": [asdict(j) | {"state": j.state.value,
                                                        "folder": str(q.folder(j))}
                                           for j in jobs]}))
            else:
                state = f"paused: {q.pause_reason}" if q.paused else "running"
                print(f"queue {q.path} ({state}), {len(jobs)} job(s)")
                print("   id  name                     state        prio  copies   course  "
                      "reason")
                for job in jobs:
                    print(_line(job))
        elif a == "show":
            job = q.get(args.job)
            print(_line(job))
            print(f"folder {q.folder(job)}")
            for h in q.history(job.id):
                print(f"  {_stamp(h.at)}  {h.old.value if h.old else '-':>12} -> "
                      f"{h.new.value:<12} {h.reason}")
        elif a == "cancel":
            print(_line(q.cancel(args.job)))
        elif a == "retry":
            print(_line(q.retry(args.job, from_course=args.from_course, replan=args.replan)))
        elif a == "move":
            print(_line(q.move(args.job, args.by)))
        elif a == "priority":
            print(_line(q.set_priority(args.job, args.value)))
        elif a == "copies":
            print(_line(q.set_copies(args.job, args.value)))
        elif a == "pause":
            q.pause(args.reason)
            print(f"queue paused: {args.reason}")
        elif a == "resume":
            q.resume()
            print("queue resumed")
    return exit_codes.OK
