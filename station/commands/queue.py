"""``knit-station queue ACTION``: the persistent job queue from the command line.

Actions: ``add MESH`` (copies the mesh into a new job folder; ``add --garment NAME [--set
KEY=VALUE …]`` queues a bundled garment with its own plan arguments), ``list`` (``--json`` for
scripts), ``show JOB`` (state history), ``cancel JOB``, ``retry JOB [--from-course N]
[--replan]`` (an exported job: export it again), ``knitted JOB [--note TEXT]`` (an exported
job was knitted from the stick: done), ``move JOB --by N``, ``priority JOB N``, ``copies JOB
N``, ``pause``, ``resume``, ``export [--out FILE]`` and ``import FILE`` (the whole queue as
JSON lines, to move it between engines: ``--queue sqlite:///…`` to ``--queue
postgresql://…``). ``add --station NAME`` pins a job to one station, ``add --pin-profile``
to stations whose machine fits its profile (same gauge, at least its needles and carriers).
Exit codes: 0 done, 3 bad input (no such job, an action the job's state does not allow, a bad
name or mesh path), 1 anything unexpected. A running worker notices every change.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

from planner.errors import InputError
from planner.params import DEFAULT_TIME, PAIR_SOURCES, STRATEGIES, TIME_FUNCTIONS, PlanParams
from planner.text import plural
from station import exit_codes
from station.commands.garment import add_garment_arguments
from station.commands.plan import end_vertex_params, loop_list, positive, vertex_list
from station.config import add_config_arguments, add_queue_argument, config_from_args

if TYPE_CHECKING:
    from station.jobs import Job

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
    p.add_argument("--course-height", type=positive, metavar="MM",
                   help="course height in mm (default 4, or the garment's)")
    p.add_argument("--wale-width", type=positive, metavar="MM",
                   help="wale width in mm (default 4, or the garment's)")
    p.add_argument("--scale", type=positive, default=1.0, metavar="S",
                   help="multiply mesh coordinates by S to get mm (default 1)")
    p.add_argument("--constraints", metavar="FILE", help="constraints file (copied into the job)")
    p.add_argument("--strategy", choices=STRATEGIES,
                   help="planner strategy (default s1, or s2 for a --garment)")
    p.add_argument("--auto-pair", action="store_true",
                   help="with --strategy s1: take singular faces from --pair-source and pair "
                        "them automatically (as knit-station plan --auto-pair)")
    p.add_argument("--pair-source", choices=PAIR_SOURCES, default="s2",
                   help="where --auto-pair finds singular faces: s2 (helix-free S2 first) or "
                        "knoppel (default s2)")
    p.add_argument("--time", choices=TIME_FUNCTIONS, default=None,
                   help="time function the rows follow: harmonic, distance or auto "
                        f"(default {DEFAULT_TIME}; as knit-station plan --time)")
    p.add_argument("--no-verify", action="store_true",
                   help="skip the virtual-bed check, the fidelity proof and the peer check "
                        "(said in the job history)")


def params_from_args(args: argparse.Namespace) -> PlanParams:
    vertex_end = args.end_vertex is not None or args.end_tips
    end = args.end if args.end is not None else (() if vertex_end else (1,))
    return PlanParams(start=args.start, end=end, **end_vertex_params(args),
                      course_height=args.course_height or 4.0,
                      wale_width=args.wale_width or 4.0, scale=args.scale,
                      constraints=args.constraints, strategy=args.strategy or "s1",
                      auto_pair=args.auto_pair, pair_source=args.pair_source,
                      time=args.time or DEFAULT_TIME, verify=not args.no_verify)


def garment_params(plan: dict, args: argparse.Namespace) -> PlanParams:
    """A garment's own plan arguments; periods, strategy and the rest as given on the line.
    Its start and ends come from the garment (its loop numbering), not from the flags."""
    from station.garment_jobs import garment_plan_params

    return garment_plan_params(plan, course_height=args.course_height,
                               wale_width=args.wale_width, constraints=args.constraints,
                               strategy=args.strategy, auto_pair=args.auto_pair,
                               pair_source=args.pair_source, time=args.time,
                               verify=not args.no_verify)


def _add(q, args: argparse.Namespace, data_root: Path) -> Job:
    if (args.mesh is None) == (args.garment is None):
        # a usage mistake, answered like argparse's own (usage line, exit 2)
        args.add_parser.error("give a MESH file or --garment NAME (one of them)")
    if args.garment is None:
        if args.settings:
            raise InputError("queue add: --set changes a --garment's measurements")
        return q.add(args.mesh, name=args.name, params=params_from_args(args),
                     profile=args.profile, copies=args.copies, priority=args.priority,
                     pins=_pins(args))
    from station.commands.garment import settings_dict

    given = [flag for flag, value in (("--start", args.start != (0,)), ("--end", args.end),
                                      ("--end-vertex", args.end_vertex),
                                      ("--end-tips", args.end_tips),
                                      ("--scale", args.scale != 1.0)) if value]
    if given:
        raise InputError(f"queue add --garment: the garment sets its start, ends and units; "
                         f"drop {' '.join(given)}")
    from station.garment_jobs import write_job_garment

    plan = write_job_garment(args.garment, settings_dict(args.settings), data_root)
    return q.add(plan["mesh"], name=args.name or args.garment,
                 params=garment_params(plan, args), profile=args.profile,
                 copies=args.copies, priority=args.priority, pins=_pins(args))


def _pins(args: argparse.Namespace) -> dict:
    """``--station`` and ``--pin-profile`` as the job's pins."""
    pins: dict = {}
    if args.station:
        pins["station"] = args.station
    if args.pin_profile:
        from planner.profile import load_profile

        profile = load_profile(args.profile)
        pins |= {"gauge": profile.gauge, "needles": profile.needles,
                 "carriers": len(profile.carriers)}
    return pins


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    add_queue_argument(parser)
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    p = sub.add_parser("add", help="queue a mesh (or a bundled garment) as a new job")
    p.add_argument("mesh", metavar="MESH", nargs="?",
                   help="OBJ, PLY, STL or OFF file (copied into the job)")
    p.add_argument("--garment", metavar="NAME",
                   help="queue a bundled garment instead of a mesh (`knit-station garment` "
                        "lists them); with --set KEY=VALUE for its measurements")
    add_garment_arguments(p)
    p.set_defaults(add_parser=p)
    p.add_argument("--name", help="job name (letters, digits, - _ .; default: the file's stem)")
    p.add_argument("--profile", metavar="TOML", help="machine profile (copied into the job)")
    p.add_argument("--copies", type=int, default=1, metavar="N", help="knit N copies")
    p.add_argument("--priority", type=int, default=0, metavar="P", help="higher runs first")
    p.add_argument("--station", metavar="NAME", help="only the station NAME may take the job")
    p.add_argument("--pin-profile", action="store_true",
                   help="only stations whose machine fits the job's --profile (or the default "
                        "one) may take it: same gauge, at least its needles and carriers")
    add_plan_arguments(p)
    p = sub.add_parser("list", help="list jobs in queue order")
    p.add_argument("--json", action="store_true", help="one JSON document for scripts")
    p = sub.add_parser("show", help="a job and its state history")
    p.add_argument("job", type=int, metavar="JOB")
    p = sub.add_parser("cancel", help="cancel a job (a running one stops at the next course)")
    p.add_argument("job", type=int, metavar="JOB")
    p = sub.add_parser("retry", help="put a failed, cancelled or interrupted job back in line "
                                     "(an exported one: export it again)")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("--from-course", type=int, metavar="N",
                   help="restart knitting at course N (keeps the planned .dat)")
    p.add_argument("--replan", action="store_true", help="plan the job again from its mesh")
    p = sub.add_parser("knitted", help="confirm that a job exported to a stick was knitted")
    p.add_argument("job", type=int, metavar="JOB")
    p.add_argument("--note", default="", metavar="TEXT", help="kept in the job's history")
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
    p = sub.add_parser("export", help="write the whole queue as JSON lines")
    p.add_argument("--out", metavar="FILE", help="write here (default: standard output)")
    p = sub.add_parser("import", help="add the jobs of a `queue export` file to this queue")
    p.add_argument("file", metavar="FILE", help="a file written by `knit-station queue export`")


def _line(job: Job) -> str:

    course = f"{job.last_course}/{job.total_courses}" if job.total_courses else "-"
    return (f"{job.id:5d}  {job.name[:24]:<24} {job.state.value:<12} {job.priority:4d}  "
            f"{job.copies_done}/{job.copies:<3} {course:>9}  {(job.station or '-')[:12]:<12} "
            f"{job.reason}")


def _export(q, out: str | None) -> None:
    import sys

    if out is None:
        for line in q.export_jsonl():
            sys.stdout.write(line + "\n")
        return
    path = Path(out)
    tmp = path.with_name(path.name + ".part")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            for line in q.export_jsonl():
                f.write(line + "\n")
        tmp.replace(path)  # never a half-written export under the asked name
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputError(f"{out}: cannot write the export: {exc.strerror}") from None
    print(f"exported {len(q.jobs())} job(s) from {q.url.shown} to {out}", file=sys.stderr)


def _import(q, file: str) -> None:
    try:
        with open(file, encoding="utf-8") as f:
            report = q.import_jsonl(f, file)
    except OSError as exc:
        raise InputError(f"{file}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"{file}: not UTF-8 text; give a `queue export` file") from None
    print(f"imported {report.jobs} job(s), {report.changes} state change(s), {report.log} log "
          f"line(s) into {q.url.shown}")
    if report.missing_folders:
        shown = ", ".join(report.missing_folders[:5])
        print(f"warning: {len(report.missing_folders)} job folder(s) not under "
              f"{q.data_root / 'jobs'} ({shown}…): copy them there before a worker takes them")


def _stamp(t: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(t))


def run(args: argparse.Namespace) -> int:
    from station.queue import open_queue

    cfg = config_from_args(args)
    with open_queue(cfg) as q:
        a = args.action
        if a == "add":
            job = _add(q, args, cfg.data_root)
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
                print(f"queue {q.path} ({state}), {plural(len(jobs), 'job')}")
                print("   id  name                     state        prio  copies   course  "
                      "station      reason")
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
        elif a == "knitted":
            from station.stick.jobs import mark_knitted

            print(_line(mark_knitted(q, args.job, args.note)))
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
        elif a == "export":
            _export(q, args.out)
        elif a == "import":
            _import(q, args.file)
    return exit_codes.OK
