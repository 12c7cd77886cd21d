"""``knit-station export (JOB | FILE.dat) --drive DIR [--name NAME] [--replace]``: write a job's
(or a file's) program to a mounted USB stick for the machine.

The program is checked first (decoded, carriers and option ranges, the virtual bed: what the
machine would refuse), named as a machine's file list shows it (1..16 ASCII letters, digits,
``-``, ``_`` and ``.dat``; default: the job's name and id, or the file's stem), written through
the stick writer (temporary name, fsync, read-back, atomic rename) and listed in the stick's
``knit-station.json``; then the stick can be pulled. A planned job becomes ``exported``; confirm
it with ``knit-station queue knitted JOB`` once knitted. Exit codes: 0 written; 3 bad input
(no such folder or job, not a mounted drive, a bad or clashing name, a job not planned yet, a
program that would not knit; nothing written); 4 the stick failed (full, read-only, pulled).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from planner.errors import InputError
from station.commands._bar import ProgressBar
from station.config import add_config_arguments, config_from_args

NAME = "export"
HELP = "write a job's (or a .dat file's) program to a mounted USB stick for the machine"
DESCRIPTION = __doc__.split("\n\n", 1)[1]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_arguments(parser)
    parser.add_argument("what", metavar="JOB|FILE.dat",
                        help="a job id from the queue, or a .dat file")
    parser.add_argument("--drive", required=True, type=Path, metavar="DIR",
                        help="the folder the stick is mounted at (e.g. /media/usb)")
    parser.add_argument("--name", help="file name on the stick (default: the job's name and "
                                       "id, or the file's stem)")
    parser.add_argument("--replace", action="store_true",
                        help="replace a different file of that name on the stick")
    parser.add_argument("--any-folder", action="store_true",
                        help="accept a folder that is not on a mounted drive (a network share "
                             "the machine reads)")


def run(args: argparse.Namespace) -> int:
    from station.stick.export import export_program
    from station.stick.manifest import MANIFEST
    from station.stick.names import check_stick_name, file_stick_name

    bar = ProgressBar(sys.stderr)
    common = {"replace": args.replace, "require_mount": not args.any_folder, "progress": bar}
    if args.what.isdigit():
        from station.queue import JobQueue
        from station.stick.jobs import export_job

        cfg = config_from_args(args)
        with JobQueue(cfg.data_root) as q:
            record = export_job(q, int(args.what), args.drive, name=args.name, **common)
            job = q.get(int(args.what))
        what = f"job {job.id} {job.name} ({job.state.value})"
    else:
        from planner.profile import load_profile

        path = Path(args.what)
        if path.suffix.lower() != ".dat":
            raise InputError(f"{path}: give a job id or a .dat file (make one with "
                             "knit-station dat program.k -o program.dat)")
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise InputError(f"{path}: cannot read the program: {exc.strerror}") from None
        cfg = config_from_args(args)
        name = check_stick_name(args.name) if args.name else file_stick_name(path)
        record = export_program(data, args.drive, name, profile=load_profile(cfg.profile_path),
                                source=str(path), **common)
        what = str(path)
    bar.done()
    e = record.entry
    print(f"exported {what} as {record.path}: {e.size} bytes, sha256 {e.sha256}")
    print(f"{e.courses} courses, yarns {' '.join(e.yarns) or '-'}; listed in "
          f"{args.drive / MANIFEST}" + (f"; replaced {record.replaced}" if record.replaced
                                          else "") + "; synced, the stick can be pulled")
    return 0
