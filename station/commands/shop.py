"""``knit-station shop``: every station of the shop's queue and what it is doing.

One line per station: name, machine, state (``live`` when its heartbeat is within its lease,
else stopped / lost / silent), current job and course, last heartbeat, jobs done today.
``--json`` prints ``{"stations": [...]}`` for scripts. Exit codes: 0, 3 bad URL, 4 the
database cannot be reached.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict

from station import exit_codes
from station.config import add_config_arguments, add_queue_argument, config_from_args

NAME = "shop"
HELP = "list the shop's stations: machine, state, job, course, heartbeat, jobs done today"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    add_queue_argument(parser)
    parser.add_argument("--json", action="store_true", help="one JSON document for scripts")


def run(args: argparse.Namespace) -> int:
    from station.queue import open_queue

    cfg = config_from_args(args)
    with open_queue(cfg) as q:
        rows = q.stations()
        now = time.time()
        if args.json:
            print(json.dumps({"queue": q.url.shown, "stations": [
                asdict(r) | {"heartbeat_age": round(now - r.heartbeat, 3)} for r in rows]}))
            return exit_codes.OK
        print(f"shop {q.url.shown}: {len(rows)} station(s), "
              f"{sum(r.live for r in rows)} live")
        print("station          machine                  state              job"
              "                      course  heartbeat  done today")
        for r in rows:
            job = f"{r.job_id} {r.job_name}" if r.job_id is not None else "-"
            course = str(r.course) if r.course is not None else "-"
            print(f"{r.name[:16]:<16} {r.machine[:24]:<24} {r.shown_state[:18]:<18} "
                  f"{job[:24]:<24} {course:>6}  {now - r.heartbeat:7.1f} s  {r.done_today:>10}")
    return exit_codes.OK
