"""A mesh read for the operator's choices (no Textual here): its facts (vertex and face counts,
boundary loops with vertex count, length and centroid) and, on a mesh with one opening, the
protrusion tips knitting from that opening would end at. Read off the UI thread."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from planner.ends import protrusion_tips
from planner.errors import KnitStationError
from planner.mesh.facts import mesh_facts
from planner.mesh.load import load_mesh


@dataclass(frozen=True)
class MeshInfo:
    path: Path
    vertices: int = 0
    faces: int = 0
    loops: tuple[dict, ...] = ()  # mesh_facts loops: id, vertices, length, centroid
    tips: tuple[int, ...] = ()  # protrusion tips from loop 0 (one opening only)
    error: str = ""  # why the mesh could not be read ("" = read)

    @property
    def loop_ids(self) -> tuple[int, ...]:
        return tuple(lp["id"] for lp in self.loops)

    def loop_lines(self) -> list[str]:
        out = []
        for lp in self.loops:
            x, y, z = lp["centroid"]
            out.append(f"loop {lp['id']}: {lp['vertices']} v, {lp['length']:.1f} mm at "
                       f"({x:.0f}, {y:.0f}, {z:.0f})")
        return out


def read_mesh_info(path: Path, scale: float = 1.0) -> MeshInfo:
    try:
        mesh = load_mesh(path, scale=scale)
        facts = mesh_facts(mesh)
    except KnitStationError as exc:
        return MeshInfo(path=Path(path), error=str(exc))
    tips: tuple[int, ...] = ()
    if len(mesh.loops) == 1:
        try:
            tips = tuple(int(v) for v in protrusion_tips(mesh, [0]))
        except KnitStationError:
            tips = ()
    return MeshInfo(path=Path(path), vertices=facts["vertices"], faces=facts["faces"],
                    loops=tuple(facts["loops"]), tips=tips)
