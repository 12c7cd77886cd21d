"""Parametric garments: meshes in millimetres from a few measurements, with the plan arguments
that knit them (``knit-station garment``). Each module builds one garment on
``planner.garments.builder``; ``GARMENTS`` lists them by name."""

from __future__ import annotations

from collections.abc import Mapping

from planner.garments import hands, simple, sock, sweater
from planner.garments.catalogue import Garment, GarmentError, GarmentMesh, Param, number_loops
from planner.mesh.record import build_mesh
from planner.mesh.validate import validate_triangles

GARMENTS: dict[str, Garment] = {g.name: g for g in (
    simple.SLEEVE, sock.GARMENT, hands.MITTEN, hands.GLOVE, simple.HAT, sweater.GARMENT)}


def garment(name: str) -> Garment:
    if name not in GARMENTS:
        raise GarmentError(f"no garment {name!r} (there are {', '.join(GARMENTS)})")
    return GARMENTS[name]


def make_garment(name: str, overrides: Mapping[str, float] | None = None) -> GarmentMesh:
    """Build garment ``name`` with ``overrides`` of its measurements."""
    g = garment(name)
    values = g.values(overrides)
    try:
        shape = g.build(values)
    except ValueError as exc:  # a junction the measurements make impossible
        raise GarmentError(f"garment {name}: {exc}; change the measurements") from None
    validate_triangles(shape.vertices, shape.faces, source=f"garment {name}")
    mesh = build_mesh(shape.vertices, shape.faces)
    return number_loops(name, values, shape, mesh)


__all__ = ["GARMENTS", "Garment", "GarmentError", "GarmentMesh", "Param", "garment",
           "make_garment"]
