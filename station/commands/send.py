"""``knit-station send FILE --port URL``: transfer a program to the machine, verified and committed.

The upload is chunked by byte offset, resumes after a lost link from the last offset the machine
acknowledged (it gives up only after 16 connections in a row that moved nothing, or after the
``--deadline``; malformed frames from the machine are counted and answered with a resync), and
ends with the machine reporting length and SHA-256 before the commit; it prints the goodput and
the retries. Before any byte is sent the file is decoded and run on the virtual bed
(``--no-verify`` skips that, and says so). Exit 0 only when the machine confirmed the committed
file; 3 when the file cannot be read, fails the check or the machine refuses it as a program;
4 when the link or the machine fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from planner.errors import InputError, KnitStationError
from station.commands._bar import ProgressBar
from station.commands.machine import add_port_arguments, open_session

NAME = "send"
HELP = "send a .dat (or knitout) file to the machine: resumable, verified, committed"
DESCRIPTION = __doc__.split("\n\n", 1)[1] if __doc__ else HELP


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="the .dat (or .k) file to send")
    add_port_arguments(parser)
    parser.add_argument("--name", help="name on the machine (default: the file's name)")
    parser.add_argument("--start", action="store_true",
                        help="start knitting once the file is committed and wait for the end")
    parser.add_argument("--no-verify", action="store_true",
                        help="send without decoding and running it on the virtual bed first")
    parser.add_argument("--profile", metavar="FILE",
                        help="machine profile TOML for the check (default: the built-in)")
    parser.add_argument("--retries", type=int, default=5, metavar="N",
                        help="reconnect attempts per link loss before giving up (default 5)")
    parser.add_argument("--deadline", type=float, default=None, metavar="SECONDS",
                        help="give up the upload after this long in all (default: 300 s + "
                             "1 s per 500 bytes)")


def run(args: argparse.Namespace) -> int:
    from drivers.session import RetryPolicy
    from drivers.session.names import check_file_name

    try:
        data = args.file.read_bytes()
    except OSError as exc:
        raise InputError(f"{args.file}: cannot read the file to send: {exc.strerror}") from None
    name = check_file_name(args.name or args.file.name)  # before the port is even opened
    if args.retries < 0:
        raise InputError(f"--retries {args.retries}: must be 0 or more")
    if args.deadline is not None and not args.deadline > 0:
        raise InputError(f"--deadline {args.deadline}: must be a positive number of seconds")
    bar = ProgressBar(sys.stderr)
    if args.no_verify:
        bar.note(f"{name}: sent unverified (--no-verify): the machine finds its faults")
    else:
        bar.note(f"{name}: verified: {check_before_sending(name, data, args.profile)}")
    session = open_session(args, retry=RetryPolicy(attempts=args.retries))
    with session:
        info = session.connect()
        bar.note(f"connected: {info.model} {info.needles} needles, firmware {info.firmware}")
        result = session.upload(name, data, progress=bar, deadline=args.deadline)
        bar.done()
        print(f"committed {result.name}: {result.size} bytes, sha256 {result.sha256}")
        print(f"goodput {result.goodput / 1000:.1f} kB/s ({result.seconds:.2f} s), "
              f"{result.resumes} resumes, {result.resyncs} resyncs, {result.malformed} "
              f"malformed frames, {session.stats().get('retransmits', 0)} retransmits")
        if args.start:
            session.start(name)
            done = session.wait_finished(progress=bar)
            bar.done()
            print(f"knitted {done.name}: {done.courses} courses")
    return 0


def check_before_sending(name: str, data: bytes, profile_path: str | None) -> str:
    """Decode the file (a .dat, or knitout text) and run it on the virtual bed; returns the
    summary, raises ``DatCheckError`` (exit 3) naming what the machine would refuse."""
    from drivers.shima.verify import DatCheckError, verify_dat
    from planner.knitout.reader import parse_knitout
    from planner.profile import load_profile
    from planner.schedule.fidelity import check_program

    profile = load_profile(profile_path)
    if not data.startswith(b";!knitout-"):
        return verify_dat(data, profile, name=name).summary()
    try:
        fabric = check_program(parse_knitout(data.decode("utf-8"), source=name), profile,
                               source=name)
    except (KnitStationError, UnicodeDecodeError) as exc:
        raise DatCheckError(f"{name}: the virtual bed refuses it: {exc}; fix the program (or "
                            "send it with --no-verify)") from None
    return f"{len(fabric.loops)} loops on the virtual bed"
