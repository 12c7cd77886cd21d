"""``knit-station garment [NAME --out FILE.obj [--set KEY=VALUE …] [--json]]``: the bundled
parametric garments (``planner.garments``).

Without a name it lists the garments and their measurements (defaults and ranges, in
millimetres). With a name it writes the garment's mesh (millimetres, OBJ) and prints the plan
arguments that knit it; ``--json`` prints them as ``{"mesh", "start", "end", "end_vertices",
"end_tips", "course_height", "wale_width"}`` (plus ``"garment"`` and ``"values"``), the way
``knit-station plan`` takes them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from planner.errors import InputError
from station import exit_codes

NAME = "garment"
HELP = "list the bundled garments, or write one's mesh and the plan arguments that knit it"


def setting(text: str) -> tuple[str, float]:
    """``"leg_length=180"`` → ``("leg_length", 180.0)``."""
    key, sep, value = text.partition("=")
    try:
        if not sep or not key.strip():
            raise ValueError
        return key.strip().replace("-", "_"), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not KEY=NUMBER (e.g. leg_length=180)") from None


def add_garment_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--set", dest="settings", type=setting, action="append", default=[],
                        metavar="KEY=VALUE",
                        help="change one measurement (repeatable; `knit-station garment` "
                             "lists them)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", nargs="?", metavar="NAME", help="garment to write")
    parser.add_argument("--out", type=Path, metavar="FILE.obj", help="where to write the mesh")
    add_garment_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the plan arguments as JSON")


def settings_dict(settings: list[tuple[str, float]]) -> dict[str, float]:
    return dict(settings)


def write_garment(name: str, settings: dict[str, float], out: Path) -> dict:
    """Build garment ``name``, write its OBJ to ``out`` and return the plan arguments."""
    from planner.garments import make_garment

    built = make_garment(name, settings)
    if out.suffix.lower() != ".obj":
        raise InputError(f"garment: --out {out} must be an .obj file")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.part")
    tmp.write_text(built.obj_text(), encoding="utf-8")
    tmp.replace(out)
    return {**built.plan_arguments(out), "garment": name, "values": built.values,
            "vertices": built.mesh.n_vertices, "faces": built.mesh.n_faces}


def _list(as_json: bool) -> int:
    from planner.garments import GARMENTS

    if as_json:
        print(json.dumps({"garments": [
            {"name": g.name, "summary": g.summary,
             "params": [{"name": p.name, "default": p.default, "unit": p.unit,
                         "help": p.help, "range": [p.low, p.high]} for p in g.params]}
            for g in GARMENTS.values()]}))
        return exit_codes.OK
    for g in GARMENTS.values():
        print(f"{g.name}: {g.summary}")
        for p in g.params:
            print(f"  {p.name:<22} {p.default:>8g} {p.unit:<8} {p.help} "
                  f"({p.low:g}..{p.high:g})")
    return exit_codes.OK


def run(args: argparse.Namespace) -> int:
    if args.name is None:
        if args.out or args.settings:
            raise InputError("garment: name a garment to write (`knit-station garment` lists "
                             "them)")
        return _list(args.json)
    if args.out is None:
        raise InputError(f"garment {args.name}: give --out FILE.obj for the mesh")
    plan = write_garment(args.name, settings_dict(args.settings), args.out)
    if args.json:
        print(json.dumps(plan))
        return exit_codes.OK
    ends = (f"--end {','.join(map(str, plan['end']))}" if plan["end"]
            else f"--end-vertex {','.join(map(str, plan['end_vertices']))}")
    print(f"wrote {args.out}: {plan['vertices']} vertices, {plan['faces']} faces (mm)")
    print(f"knit it with: knit-station plan {args.out} --start "
          f"{','.join(map(str, plan['start']))} {ends} --course-height "
          f"{plan['course_height']:g} --wale-width {plan['wale_width']:g} --strategy "
          f"{plan['strategy']} --time {plan['time']} --out DIR")
    return exit_codes.OK
