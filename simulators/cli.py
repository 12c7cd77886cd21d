"""``knit-sim``: the software knitting machine as a process (a pty or a TCP port).

    knit-sim --serial [--baud 115200]        # prints the pty path to open
    knit-sim --tcp 127.0.0.1:7000            # prints socket://127.0.0.1:7000 (PORT 0: any)
    knit-sim --tcp 0.0.0.0:7000 --allow-remote --token-file T   # other computers, with a token
    options: --profile FILE --store DIR --speed PASSES_PER_S --fabric FILE.json --journal F
    faults:  --faults FILE.toml, --corrupt RATE --drop RATE --disconnect-every BYTES
             --disconnects N --stall-at BYTES --stall-seconds S --reboot-at BYTES
             --yarn-break-at COURSE --jam-at COURSE --drop-stitch-at COURSE --yarn-out K:METRES
             --door-open-at COURSE --bad-frames-every BYTES --seed N (flags override the file)

The first line on stdout is the address (``port: PATH_OR_URL``), flushed, so a script or test
can read it; the simulator then serves until SIGINT / SIGTERM and exits 0. Bad flags or files
exit 2 / 3 with one line on stderr.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence

from drivers.session.identity import read_token
from planner.errors import KnitStationError
from planner.profile import load_profile
from simulators.faults import FaultConfigError, FaultPlan, load_faults, with_overrides
from simulators.server import start_simulator
from simulators.speed import DEFAULT_SPEED
from simulators.tcp_endpoint import RemoteRefused


def _address(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST:PORT, e.g. 127.0.0.1:7000")
    return host or "127.0.0.1", int(port)


def _version(text: str) -> tuple[int, int]:
    major, sep, minor = text.partition(".")
    if not (major.isdigit() and (not sep or minor.isdigit())):
        raise argparse.ArgumentTypeError(f"{text!r}: expected MAJOR.MINOR, e.g. 1.0")
    return int(major), int(minor or 0)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="knit-sim", description="Simulated V-bed knitting machine "
                                "speaking the knit-station link protocol.")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--serial", action="store_true", help="serve on a new pty (prints it)")
    where.add_argument("--tcp", type=_address, metavar="HOST:PORT",
                       help="serve on a TCP port (PORT 0 picks a free one)")
    p.add_argument("--allow-remote", action="store_true",
                   help="allow a --tcp address other than loopback (needs --token-file)")
    p.add_argument("--token-file", metavar="FILE",
                   help="shared token (first line) every host must send in its HELLO")
    p.add_argument("--baud", type=int, default=None,
                   help="throttle the pty to this baud rate (default: unthrottled)")
    p.add_argument("--profile", help="machine profile TOML (default SWG091N2)")
    p.add_argument("--store", help="keep every committed file under its name in DIR")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED,
                   help=f"carriage passes per second (default {DEFAULT_SPEED:g}, as the station "
                        "config's sim_speed; 0 = as fast as possible)")
    p.add_argument("--fabric", help="write the fabric made (loops and parents, JSON) here at "
                                    "the end of each job")
    p.add_argument("--journal", help="append one JSON line per job start, finish and fault "
                                     "(file, sha256, course) to this file")
    p.add_argument("--protocol-version", type=_version, default=None, metavar="MAJOR.MINOR",
                   help="claim another protocol version (to test a host's refusal)")
    f = p.add_argument_group("fault injection")
    f.add_argument("--faults", help="fault plan TOML (see simulators/faults.py)")
    f.add_argument("--corrupt", type=float, metavar="RATE", help="byte corruption rate")
    f.add_argument("--drop", type=float, metavar="RATE", help="byte loss rate")
    f.add_argument("--disconnect-every", type=int, metavar="BYTES",
                   help="cut each connection after BYTES")
    f.add_argument("--disconnects", type=int, metavar="N", help="at most N planned cuts")
    f.add_argument("--stall-at", type=int, metavar="BYTES",
                   help="stop answering once, after BYTES received")
    f.add_argument("--stall-seconds", type=float, metavar="S", help="stall length (default 1)")
    f.add_argument("--reboot-at", type=int, metavar="BYTES",
                   help="power-cycle once after BYTES received")
    f.add_argument("--yarn-break-at", type=int, metavar="COURSE",
                   help="the yarn breaks when this course is reached")
    f.add_argument("--jam-at", type=int, metavar="COURSE",
                   help="the carriage jams at this course (needs knit-station machine clear)")
    f.add_argument("--drop-stitch-at", type=int, metavar="COURSE",
                   help="a loop falls off a needle at this course (a ladder)")
    f.add_argument("--yarn-out", metavar="CARRIER:METRES",
                   help="this carrier's cone is empty after METRES of yarn")
    f.add_argument("--door-open-at", type=int, metavar="COURSE",
                   help="a safety door opens at this course")
    f.add_argument("--bad-frames-every", type=int, metavar="BYTES",
                   help="send two malformed frames after every BYTES received")
    f.add_argument("--seed", type=int, help="random seed of corruption and loss")
    p.add_argument("-v", "--verbose", action="store_true", help="log link and state changes")
    return p


def fault_plan(args: argparse.Namespace) -> FaultPlan:
    plan = load_faults(args.faults) if args.faults else FaultPlan()
    return with_overrides(plan, corrupt=args.corrupt, drop=args.drop,
                          disconnect_every=args.disconnect_every, disconnects=args.disconnects,
                          stall_at=args.stall_at, stall_seconds=args.stall_seconds,
                          reboot_at=args.reboot_at, yarn_break_at=args.yarn_break_at,
                          jam_at=args.jam_at, drop_stitch_at=args.drop_stitch_at,
                          yarn_out=args.yarn_out, door_open_at=args.door_open_at,
                          bad_frames_every=args.bad_frames_every, seed=args.seed)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="knit-sim: %(message)s", stream=sys.stderr)
    try:
        if args.speed < 0:
            raise FaultConfigError(f"--speed {args.speed}: must be >= 0")
        faults = fault_plan(args)
        profile = load_profile(args.profile)
        token = read_token(args.token_file) if args.token_file else ""
        if args.allow_remote and not token:
            raise RemoteRefused("--allow-remote needs --token-file FILE: the shared token "
                                "every host must then send in its HELLO")
        options = dict(store=args.store, faults=faults, speed=args.speed or None,
                       fabric_out=args.fabric, journal=args.journal, token=token)
        if args.protocol_version is not None:
            options["version"] = args.protocol_version
        if args.serial:
            handle = start_simulator(profile, kind="pty", baudrate=args.baud, **options)
        else:
            host, port = args.tcp
            handle = start_simulator(profile, kind="tcp", host=host, port=port,
                                     allow_remote=args.allow_remote, **options)
    except KnitStationError as exc:
        print(f"knit-sim: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        print(f"knit-sim: error: cannot open the endpoint: {exc}", file=sys.stderr)
        return 4
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    print(f"port: {handle.url}", flush=True)
    try:
        while not done.wait(0.5):
            pass
    finally:
        handle.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
