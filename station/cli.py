"""``knit-station`` entry point: builds one argparse tree from ``station.commands.*``.

Errors of the project's hierarchy (``planner.errors.KnitStationError``) are printed as one line
``knit-station: error: …`` on stderr and turn into their ``exit_code``; anything else is a bug
and keeps its traceback. With no subcommand the operator UI starts.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

import station.commands
from planner.errors import KnitStationError
from station import exit_codes


def _command_modules() -> list:
    mods = []
    for info in pkgutil.iter_modules(station.commands.__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"station.commands.{info.name}")
        if hasattr(mod, "NAME") and hasattr(mod, "run"):
            mods.append(mod)
    return sorted(mods, key=lambda m: m.NAME)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="knit-station",
        description="Plan, schedule, encode and knit garment meshes on a V-bed knitting machine.",
    )
    # also accepted before the sub-command (``knit-station --config C worker``); their own
    # dests, because a sub-parser's defaults would overwrite values parsed before it
    parser.add_argument("--config", dest="global_config", metavar="FILE",
                        help="station config TOML, for the commands that read one")
    parser.add_argument("--data-root", dest="global_data_root", metavar="DIR",
                        help="queue database and job folders (overrides data_root)")
    parser.add_argument("--queue", dest="global_queue", metavar="URL",
                        help="the job queue URL, for the commands that use it")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _command_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION",
                                                                         mod.HELP))
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def merge_globals(args: argparse.Namespace) -> argparse.Namespace:
    """Options given before the sub-command fill the sub-command's own where it left them
    unset (the one after the sub-command wins)."""
    for name in ("config", "data_root", "queue"):
        given = getattr(args, f"global_{name}", None)
        if given is not None and getattr(args, name, None) is None:
            setattr(args, name, given)
    return args


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run = getattr(args, "_run", None)
    if run is None:
        if not any(m.NAME == "ui" for m in _command_modules()):
            parser.print_help()
            return exit_codes.USAGE
        args = parser.parse_args([*(argv if argv is not None else sys.argv[1:]), "ui"])
        run = args._run
    args = merge_globals(args)
    try:
        return int(run(args) or 0)
    except KnitStationError as exc:
        print(f"knit-station: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("knit-station: interrupted", file=sys.stderr)
        return exit_codes.INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
