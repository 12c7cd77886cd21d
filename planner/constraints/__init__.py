"""Linear constraints on the spinning forms σ_c (courses) and σ_w (wales), paper §3.2 / §4.1.

Every record (``records``) compiles into rows of one sparse equality system per form,
``A σ + C k = b`` with integer unknowns k (``system.EqualitySystem``), each row labelled with the
entry it came from. Points and the in-face routine ``f(end) − f(start)`` are in ``points``;
shortest edge paths in ``paths``; the TOML constraints file in ``tomlfile``.
"""

from planner.constraints.errors import ConstraintConflictError, ConstraintError
from planner.constraints.points import (
    SurfacePoint,
    face_difference,
    point_at_vertex,
    point_on_edge,
)
from planner.constraints.records import (
    BoundaryAlignment,
    BoundaryTight,
    Constraint,
    FaceIndex,
    HelixElimination,
    LevelSet,
    PointPath,
    Polyline,
    StripeAlignment,
    StripePlacement,
    VertexPath,
    WaleClosure,
)
from planner.constraints.system import ConstraintSet, EqualitySystem, compile_system
from planner.constraints.tomlfile import load_constraints, parse_constraints

__all__ = [
    "BoundaryAlignment", "BoundaryTight", "Constraint", "ConstraintConflictError",
    "ConstraintError", "ConstraintSet", "EqualitySystem", "FaceIndex", "HelixElimination",
    "LevelSet", "PointPath", "Polyline", "StripeAlignment", "StripePlacement", "SurfacePoint",
    "VertexPath", "WaleClosure", "compile_system", "face_difference", "load_constraints",
    "parse_constraints", "point_at_vertex", "point_on_edge",
]
