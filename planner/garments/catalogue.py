"""Garment records: measurements in, a mesh and the plan arguments that knit it out.

A ``Garment`` names its measurements (``Param``: default, unit, allowed range, meaning) and a
``build`` that turns them into a ``Shape``: vertices and faces in millimetres, the openings where
knitting starts and ends (by their centres, matched to the mesh's boundary loop ids after it is
built) and the closed tips it ends at (vertex ids). ``GarmentMesh.plan_arguments`` is what
``knit-station plan`` needs to knit it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.errors import InputError
from planner.mesh.record import Mesh


class GarmentError(InputError):
    """A garment name or measurement that cannot be used (exit 3)."""


@dataclass(frozen=True)
class Param:
    name: str
    default: float
    unit: str
    help: str
    low: float
    high: float


@dataclass(frozen=True)
class Shape:
    """What a garment builder returns (before the mesh's loops are numbered)."""

    vertices: np.ndarray
    faces: np.ndarray
    start_openings: tuple[np.ndarray, ...]  # centres of the openings knitting starts at
    end_openings: tuple[np.ndarray, ...] = ()  # centres of the openings it ends at
    end_vertices: tuple[int, ...] = ()  # closed tips it ends at


@dataclass(frozen=True)
class Garment:
    name: str
    summary: str
    params: tuple[Param, ...]
    build: Callable[[Mapping[str, float]], Shape]

    def values(self, overrides: Mapping[str, float] | None = None) -> dict[str, float]:
        """The defaults with ``overrides`` applied, every one checked against its range."""
        known = {p.name: p for p in self.params}
        values = {p.name: p.default for p in self.params}
        for key, value in (overrides or {}).items():
            if key not in known:
                raise GarmentError(f"garment {self.name}: no measurement {key!r} (it has "
                                   f"{', '.join(known)})")
            p = known[key]
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and p.low <= value <= p.high):
                raise GarmentError(f"garment {self.name}: {key} = {value!r} is outside "
                                   f"{p.low:g}..{p.high:g} {p.unit}")
            values[key] = float(value)
        return values


@dataclass
class GarmentMesh:
    """A built garment: its mesh and the plan arguments (loop ids as the mesh numbers them)."""

    name: str
    values: dict[str, float]
    mesh: Mesh
    start: list[int]
    end: list[int] = field(default_factory=list)
    end_vertices: list[int] = field(default_factory=list)

    def plan_arguments(self, mesh_path: str | Path) -> dict:
        """How ``plan`` should knit this garment: its loops and ends, its periods, S2, and the
        ``auto`` time function (harmonic, or distance where the harmonic plan's stitches are
        uneven: the mitten's and the sweater's wales are, at 89-90 %)."""
        return {"mesh": str(mesh_path), "start": self.start, "end": self.end,
                "end_vertices": self.end_vertices, "end_tips": False,
                "course_height": self.values["course_height"],
                "wale_width": self.values["wale_width"], "strategy": "s2", "time": "auto"}

    def obj_text(self) -> str:
        lines = [f"# knit station garment {self.name} (planner.garments), millimetres: "
                 + ", ".join(f"{k}={v:g}" for k, v in self.values.items())]
        lines += [f"v {x:.4f} {y:.4f} {z:.4f}" for x, y, z in self.mesh.vertices]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in self.mesh.faces]
        return "\n".join(lines) + "\n"


def period_params(course: float, wale: float) -> tuple[Param, ...]:
    """The two plan periods every garment carries (the knit's gauge)."""
    return (Param("course_height", course, "mm", "knit-graph row spacing P_c (plan "
                  "--course-height)", 1.0, 50.0),
            Param("wale_width", wale, "mm", "wale spacing P_w (plan --wale-width)", 1.0, 50.0))


def number_loops(name: str, values: dict[str, float], shape: Shape, mesh: Mesh) -> GarmentMesh:
    """Match the shape's openings to the mesh's boundary loops by their centres."""
    centroids = np.array([lp.centroid for lp in mesh.loops]).reshape(-1, 3)

    def loop_of(centre: np.ndarray) -> int:
        return int(mesh.loops[int(np.argmin(np.linalg.norm(centroids - centre, axis=1)))].id)

    start = [loop_of(c) for c in shape.start_openings]
    end = [loop_of(c) for c in shape.end_openings]
    if len(set(start + end)) != len(start) + len(end) or len(mesh.loops) != len(start) + len(end):
        raise AssertionError(f"garment {name}: openings do not match the mesh's "
                             f"{len(mesh.loops)} boundary loops")
    return GarmentMesh(name, values, mesh, start, end, [int(v) for v in shape.end_vertices])
