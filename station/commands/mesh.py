"""``knit-station mesh MESH [--json] [--scale S]``: mesh facts and boundary loops.

Prints vertex and face counts and one line per boundary loop (id, vertex count, length,
centroid) so an operator or a script can choose ``--start`` / ``--end`` for ``plan``. ``--json``
prints ``{"vertices", "faces", "loops": [{"id", "vertices", "length", "centroid"}], "bbox":
{"min", "max", "size"}, "area", "median_edge"}`` (mm, mm², mm: ``planner.mesh.size``). A mesh
that cannot be planned is refused with the reason (exit 3).
"""

from __future__ import annotations

import argparse
import json

from planner.text import plural
from station import exit_codes

NAME = "mesh"

HELP = "show a mesh's size and boundary loops (to choose --start / --end for plan)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("mesh", metavar="MESH", help="OBJ, PLY, STL or OFF file")
    parser.add_argument("--json", action="store_true", help="print the facts as JSON")
    parser.add_argument("--scale", type=float, default=1.0, metavar="S",
                        help="multiply coordinates by S to get millimetres (default 1)")


def run(args: argparse.Namespace) -> int:
    from planner.mesh.facts import mesh_facts
    from planner.mesh.load import load_mesh
    from planner.mesh.size import size_facts

    mesh = load_mesh(args.mesh, scale=args.scale)
    facts = {**mesh_facts(mesh), **size_facts(mesh)}
    if args.json:
        print(json.dumps(facts))
        return exit_codes.OK
    print(f"{args.mesh}: {facts['vertices']} vertices, {facts['faces']} faces, "
          f"{plural(len(facts['loops']), 'boundary loop')} (lengths in mm)")
    sx, sy, sz = facts["bbox"]["size"]
    print(f"  size {sx:.1f} × {sy:.1f} × {sz:.1f} mm, area {facts['area']:.1f} mm², "
          f"median edge {facts['median_edge']:.3g} mm")
    for lp in facts["loops"]:
        x, y, z = lp["centroid"]
        print(f"  loop {lp['id']}: {lp['vertices']:5d} vertices  length {lp['length']:10.3f}  "
              f"centroid ({x:.3f}, {y:.3f}, {z:.3f})")
    return exit_codes.OK
