"""``knit-station machine status|start|pause|resume|abort|clear|ports --port URL``.

``status`` prints what the machine reports (state, model, selected file, course n of N, fault)
and the link-health counters. ``start`` knits the selected (or named) file, optionally from a
course, and with ``--wait`` follows it to the end. The port is a URL or device path that
``drivers.session.open_port`` understands (``/dev/ttyUSB0``, ``socket://127.0.0.1:7000``,
``knitsim://NAME``, ``usb://VID:PID``); without ``--port`` the station config's machine port is
used. One host holds the machine at a time: from another host ``status`` works read-only and
the rest is refused as busy (naming the holder) unless ``--take-over`` (for a crashed holder).
``ports`` lists the serial ports the OS knows (ptys and URLs are never listed). On a USB-stick
port (``drive://DIR``, ``folder://DIR``) ``status`` tells what the stick holds (mounted, space,
the programs stations wrote to it) and job control is refused: the machine knits from the stick
at its own panel. Exit 0 on success, 4 when the machine refuses or cannot be reached (or the
stick cannot take a program).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from typing import TYPE_CHECKING

from planner.errors import InputError
from station import exit_codes
from station.commands._bar import ProgressBar

if TYPE_CHECKING:
    from drivers.session import MachineSession
    from drivers.session.records import MachineInfo

NAME = "machine"
HELP = "machine status and job control (start, pause, resume, abort) over the link"
DESCRIPTION = __doc__.split("\n\n", 1)[1] if __doc__ else HELP


def add_port_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", metavar="URL",
                        help="machine port: device path, socket://HOST:PORT, knitsim://NAME or "
                             "usb://VID:PID (default: the station config's machine port)")
    parser.add_argument("--take-over", action="store_true",
                        help="take the machine from a host that holds it but crashed")
    parser.add_argument("--token-file", metavar="FILE",
                        help="the machine's shared token (default: $KNIT_STATION_TOKEN)")


def open_session(args: argparse.Namespace, **options) -> MachineSession:
    """A session on the port, with this host's token and ``--take-over`` as asked."""
    from drivers.session import MachineSession, open_port
    from drivers.session.identity import read_token

    url = port_url(args)
    return MachineSession(open_port(url), port=url, token=read_token(args.token_file),
                          take_over=args.take_over, **options)


def port_url(args: argparse.Namespace) -> str:
    if args.port:
        return args.port
    from station.config import SIM_PORT, load_config

    port = load_config(None).machine_port
    if port == SIM_PORT:
        raise InputError("no machine port: pass --port URL (the config says 'sim', which "
                         "only the worker and demo start by themselves)")
    return port


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    status = sub.add_parser("status", help="print the machine state and link counters")
    add_port_arguments(status)
    status.add_argument("--json", action="store_true",
                        help="one JSON object: machine, state, file, sha256, course, courses, "
                             "fault, link (for scripts)")
    start = sub.add_parser("start", help="start knitting the selected or named file")
    add_port_arguments(start)
    start.add_argument("name", nargs="?", default="", help="file in machine memory")
    start.add_argument("--from-course", type=int, default=0, metavar="N",
                       help="start at course N (1-based; 0 = the beginning)")
    start.add_argument("--wait", action="store_true", help="follow the job to its end")
    sub.add_parser("ports", help="list the serial ports this computer has (USB adapters)")
    for action, text in (("pause", "pause the running job"),
                         ("resume", "resume a paused job"),
                         ("abort", "abort the job (the file stays selected)"),
                         ("clear", "tell the machine a jam was cleared (then start again)")):
        add_port_arguments(sub.add_parser(action, help=text))


def run(args: argparse.Namespace) -> int:
    from drivers.session.names import check_file_name

    if args.action == "ports":
        return _list_ports()
    from station.stick.port import is_drive_port

    if is_drive_port(port_url(args)):
        return _stick(args)
    if args.action == "start" and args.name:
        check_file_name(args.name)  # before the port is opened: nothing is sent for a bad name
    session = open_session(args)
    with session:
        info = session.connect()
        if args.action == "status":
            if args.json:
                print(json.dumps(status_document(session, info)))
            else:
                _print_status(session, info)
        elif args.action == "start":
            if args.from_course < 0:
                raise InputError(f"--from-course {args.from_course}: must be 0 or more")
            session.start(args.name, from_course=args.from_course)
            print(f"started {session.status().file}")
            if args.wait:
                bar = ProgressBar(sys.stderr)
                done = session.wait_finished(progress=bar)
                bar.done()
                print(f"knitted {done.name}: {done.courses} courses")
        else:
            getattr(session, args.action)()
            print(f"{args.action}: machine is {session.state}")
    return 0


def status_document(session: MachineSession, info: MachineInfo) -> dict:
    """What ``status --json`` prints: the machine's own report, its identity, link counters."""
    return {"machine": asdict(info), **session.status().to_dict(), "link": session.stats()}


def _print_status(session: MachineSession, info: MachineInfo) -> None:
    st = session.status()
    print(f"machine   {info.model}, gauge {info.gauge}, {info.needles} needles, "
          f"firmware {info.firmware}, protocol {info.protocol}")
    print(f"state     {st.state}")
    print(f"file      {st.file or '-'}" + (f" (sha256 {st.sha256})" if st.sha256 else ""))
    if st.courses:
        carriers = " ".join(st.carriers) or "-"
        print(f"progress  course {st.course} of {st.courses}, {st.pass_} passes done, "
              f"carriers {carriers}")
    if st.fault_reason:
        print(f"fault     {st.fault_reason} (code {st.fault_code}, course {st.fault_course})")
    health = session.stats()
    print("link      " + ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                                    for k, v in health.items()))


def _stick(args: argparse.Namespace) -> int:
    """A USB-stick port (``drive://DIR``, ``folder://DIR``): ``status`` tells what the stick
    holds; the machine knits from it at its own panel, so job control has no link to use."""
    from station.stick.port import parse_drive_port
    from station.stick.status import size_text, stick_status

    url = port_url(args)
    if args.action != "status":
        raise InputError(f"machine {args.action} --port {url}: a USB stick is not a link to the "
                         "machine; start, pause and abort at the machine's panel, then record "
                         "the result with 'knit-station queue knitted JOB'")
    folder, require_mount = parse_drive_port(url)
    st = stick_status(folder, require_mount=require_mount)
    if args.json:
        print(json.dumps({"stick": asdict(st), "state": st.state}))
    else:
        print(f"stick     {st.folder}")
        print(f"state     {st.state}" + (f": {st.problem}" if st.problem else ""))
        if st.mounted:
            print(f"space     {size_text(st.free)} free of {size_text(st.total)}")
            print(f"programs  {len(st.files)} written by knit stations"
                  + "".join(f"\n  {e.name}  {e.courses} courses  job {e.job or '-'} "
                            f"{e.job_name}  written {e.written}" for e in st.files))
    return exit_codes.MACHINE if st.problem else exit_codes.OK


def _os_ports():
    """The OS's serial ports (pyserial ``comports``); tests replace this source."""
    from serial.tools import list_ports

    return list_ports.comports()


def _list_ports() -> int:
    from drivers.transports.discovery import list_ports

    ports = list_ports(_os_ports)
    if not ports:
        print("no serial ports found (a simulator: knit-sim --serial or --tcp prints its port)")
    for p in ports:
        ids = f" [{p.vid:04x}:{p.pid:04x}]" if p.vid is not None and p.pid is not None else ""
        print(f"{p.device}\t{p.description or '-'}{ids}")
    return 0
