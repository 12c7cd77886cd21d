"""``knit-station dat``: knitout → Shima ``.dat``, and ``.dat`` → knitout or a row listing.

    knit-station dat program.k -o program.dat     encode (default output: program.dat)
    knit-station dat --decode program.dat         print the decoded knitout (or -o FILE)
    knit-station dat --dump program.dat           list rows with their option values

Refusals name the knitout line; unreadable ``.dat`` files name the byte offset or row (exit 3).
Encoder warnings (ignored extensions) go to stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from planner.errors import InputError
from station import exit_codes

NAME = "dat"
HELP = "encode knitout as a Shima .dat, or decode / dump a .dat"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="knitout .k to encode, or .dat with "
                        "--decode / --dump")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--decode", action="store_true", help="decode a .dat to knitout")
    mode.add_argument("--dump", action="store_true", help="list a .dat's rows and options")
    parser.add_argument("-o", "--output", metavar="PATH",
                        help="output file (encode: default FILE with .dat; decode: stdout)")
    parser.add_argument("--profile", metavar="TOML", help="machine profile (default SWG091N2)")


def _read_bytes(path: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from None


def _write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_bytes(data)
        tmp.replace(path)
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror}") from None


def run(args: argparse.Namespace) -> int:
    from drivers.shima import decode_dat, dump_dat, encode_dat
    from drivers.shima.errors import DatFormatError
    from planner.knitout import knitout_text, read_knitout
    from planner.profile import load_profile

    profile = load_profile(args.profile)
    if args.decode or args.dump:
        data = _read_bytes(args.file)
        try:
            text = dump_dat(data) if args.dump else knitout_text(decode_dat(data, profile))
        except DatFormatError as exc:
            raise DatFormatError(exc.reason, offset=exc.offset, row=exc.row,
                                 path=args.file) from None
        if args.output:
            _write(Path(args.output), text.encode("utf-8"))
        else:
            sys.stdout.write(text)
        return exit_codes.OK
    program = read_knitout(args.file)
    warnings: list[str] = []
    data = encode_dat(program, profile, source=args.file, warnings=warnings)
    for w in warnings:
        print(f"knit-station: warning: {args.file}: {w}", file=sys.stderr)
    out = Path(args.output) if args.output else Path(args.file).with_suffix(".dat")
    _write(out, data)
    print(f"{out}: {len(data)} bytes", file=sys.stderr)
    return exit_codes.OK
