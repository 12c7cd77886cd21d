"""The constraints file (TOML). Every table is optional; unknown tables or keys are errors.

Schema, by example::

    [options]
    root_loop = 0              # course texture α ≡ 0 here; placement paths start here
    boundary_alignment = true  # course: σ_c = 0 on every boundary edge (4b)
    boundary_tight = true      # course: ∫ = Pk + P/2 from the root loop to each other loop (4e)
    wale_closure = true        # wale: ∮ σ_w = Pk on every loop but the last (5)

    [[face_index]]             # stripe index on a face (§3.2.1)
    form = "course"            # "course" (default) or "wale", in every entry
    face = 120
    index = 1                  # an integer, or "free"

    [[level_set]]              # ∫_γ σ = value (§3.2.3)
    name = "join-pair"         # optional, used in messages (default "level_set[i]")
    vertices = [12, 40]        # a path: vertex ids (gaps filled by shortest edge paths), or
    # from = {face = 7, bary = [0.2, 0.3, 0.5]}   two surface points, or
    # to = {vertex = 9}
    # points = [{edge = [3, 4], t = 0.5}, ...]    a polyline (consecutive points share a face)
    value = 0.0                # optional, default 0

    [[helix_elimination]]      # ∮_γ σ = 0 on a vertex cycle (closed automatically)
    cycle = [3, 14, 25, 36]

    [[placement]]              # ∫ from a boundary to the point = Pk + P/4 (course only)
    point = {face = 7, bary = [0.2, 0.3, 0.5]}
    from_loop = 0              # optional, default the root loop (another loop: offset −P/4)

    [[alignment]]              # the polyline is a piece of one level set (brush)
    points = [{edge = [3, 4], t = 0.5}, {edge = [4, 15], t = 0.25}]

A surface point is ``{face = f, bary = [b0, b1, b2]}`` (on the face's corners),
``{vertex = v}`` or ``{edge = [i, j], t = s}`` (the point ``(1 − s)·x_i + s·x_j``).
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any

from planner.constraints.errors import ConstraintError
from planner.constraints.points import SurfacePoint, point_at_vertex, point_on_edge
from planner.constraints.records import (
    FORMS,
    Constraint,
    FaceIndex,
    HelixElimination,
    LevelSet,
    PointPath,
    Polyline,
    StripeAlignment,
    StripePlacement,
    VertexPath,
)
from planner.constraints.system import ConstraintSet
from planner.mesh.record import Mesh
from planner.tomlio import read_toml

#: Largest |index| of a [[face_index]] entry (far past any garment, far below int64).
MAX_INDEX = 1_000_000
OPTIONS = {"root_loop": int, "boundary_alignment": bool, "boundary_tight": bool,
           "wale_closure": bool}
KEYS = {
    "face_index": ({"face", "index"}, set()),
    "level_set": (set(), {"vertices", "from", "to", "points", "value"}),
    "helix_elimination": ({"cycle"}, set()),
    "placement": ({"point"}, {"from_loop"}),
    "alignment": ({"points"}, set()),
}


def load_constraints(path: str | FsPath, mesh: Mesh) -> ConstraintSet:
    """Read and check a constraints file against ``mesh`` (ids are checked when compiled)."""
    path = FsPath(path)
    # the shared reader: a file that is not UTF-8 is a ConstraintError naming the byte, not a
    # UnicodeDecodeError (which the worker used to report as an internal error)
    data = read_toml(path, ConstraintError, "the constraints file")
    return parse_constraints(data, mesh, str(path))


def parse_constraints(data: dict[str, Any], mesh: Mesh, source: str = "constraints"
                      ) -> ConstraintSet:
    unknown = set(data) - set(KEYS) - {"options"}
    if unknown:
        raise ConstraintError(f"{source}: unknown table(s) {sorted(unknown)}; known: "
                              f"options, {', '.join(KEYS)}")
    opts = data.get("options", {})
    if not isinstance(opts, dict):
        raise ConstraintError(f"{source}: [options] must be a table")
    for key, value in opts.items():
        if key not in OPTIONS:
            raise ConstraintError(f"{source}: [options] has unknown key {key!r}; known: "
                                  f"{', '.join(OPTIONS)}")
        if type(value) is not OPTIONS[key]:
            raise ConstraintError(f"{source}: [options] {key} must be {OPTIONS[key].__name__}, "
                                  f"got {value!r}")
    entries: list[Constraint] = []
    for kind, (required, optional) in KEYS.items():
        items = data.get(kind, [])
        if not isinstance(items, list):
            raise ConstraintError(f"{source}: {kind} must be an array of tables ([[{kind}]])")
        for i, item in enumerate(items):
            entries.append(_entry(kind, i, item, required, optional, mesh, source))
    return ConstraintSet(tuple(entries), source=source, root_loop_given="root_loop" in opts,
                         **opts)


def _entry(kind: str, i: int, item: Any, required: set[str], optional: set[str], mesh: Mesh,
           source: str) -> Constraint:
    label = f"{kind}[{i}]"
    if not isinstance(item, dict):
        raise ConstraintError(f"{source}: {label} must be a table")
    if "name" in item:
        label = f"{label} '{item['name']}'"

    def fail(msg: str) -> ConstraintError:
        return ConstraintError(f"{source}: {label}: {msg}")

    missing = required - set(item)
    if missing:
        raise fail(f"missing field(s) {sorted(missing)}")
    extra = set(item) - required - optional - {"name", "form"}
    if extra:
        raise fail(f"unknown field(s) {sorted(extra)}; allowed: "
                   f"{sorted(required | optional | {'name', 'form'})}")
    form = item.get("form", "course")
    if form not in FORMS:
        raise fail(f"form must be \"course\" or \"wale\", got {form!r}")
    if kind == "face_index":
        index = item["index"]
        if index == "free":
            index = None
        elif type(index) is not int:
            raise fail(f"index must be an integer or \"free\", got {index!r}")
        elif abs(index) > MAX_INDEX:  # the solver keeps indices as int64
            raise fail(f"index = {index} is beyond ±{MAX_INDEX}; a stripe index counts "
                       "stripes round one face")
        return FaceIndex(_int(item["face"], "face", fail), index, form, label)
    if kind == "level_set":
        value = item.get("value", 0.0)
        if type(value) not in (int, float) or not math.isfinite(value):
            raise fail(f"value must be a finite number, got {value!r}")
        return LevelSet(_path(item, mesh, fail), float(value), form, label)
    if kind == "helix_elimination":
        return HelixElimination(VertexPath(_ints(item["cycle"], "cycle", fail)), form, label)
    if kind == "placement":
        from_loop = item.get("from_loop")
        if from_loop is not None:
            from_loop = _int(from_loop, "from_loop", fail)
        return StripePlacement(_point(item["point"], mesh, fail, "point"), from_loop, form,
                               label)
    return StripeAlignment(Polyline(_points(item["points"], mesh, fail)), form, label)


def _int(v: Any, what: str, fail) -> int:
    if type(v) is not int:
        raise fail(f"{what} must be an integer id, got {v!r}")
    return v


def _ints(v: Any, what: str, fail) -> tuple[int, ...]:
    if not isinstance(v, list):
        raise fail(f"{what} must be a list of vertex ids, got {v!r}")
    return tuple(_int(x, f"{what} entry", fail) for x in v)


def _path(item: dict, mesh: Mesh, fail) -> VertexPath | PointPath | Polyline:
    given = [k for k in ("vertices", "points") if k in item] + (
        ["from/to"] if "from" in item or "to" in item else [])
    if len(given) != 1:
        raise fail("give the path exactly one way: vertices = [...], from = {...} with "
                   "to = {...}, or points = [...]" + (f" (got {given})" if given else ""))
    if "vertices" in item:
        return VertexPath(_ints(item["vertices"], "vertices", fail))
    if "points" in item:
        return Polyline(_points(item["points"], mesh, fail))
    if "from" not in item or "to" not in item:
        raise fail("a two-point path needs both from = {...} and to = {...}")
    return PointPath(_point(item["from"], mesh, fail, "from"), _point(item["to"], mesh, fail,
                                                                       "to"))


def _points(v: Any, mesh: Mesh, fail) -> tuple[SurfacePoint, ...]:
    if not isinstance(v, list):
        raise fail(f"points must be a list of surface points, got {v!r}")
    return tuple(_point(p, mesh, fail, f"points[{i}]") for i, p in enumerate(v))


def _point(p: Any, mesh: Mesh, fail, what: str) -> SurfacePoint:
    if not isinstance(p, dict):
        raise fail(f"{what} must be a table like {{face = 7, bary = [0.2, 0.3, 0.5]}}, "
                   f"{{vertex = 9}} or {{edge = [3, 4], t = 0.5}}")
    keys = set(p)
    if keys == {"face", "bary"}:
        b = p["bary"]
        if not (isinstance(b, list) and len(b) == 3
                and all(type(x) in (int, float) for x in b)):
            raise fail(f"{what}.bary must be three numbers, got {b!r}")
        return SurfacePoint(_int(p["face"], f"{what}.face", fail),
                            tuple(float(x) for x in b))  # type: ignore[arg-type]
    if keys == {"vertex"}:
        v = _int(p["vertex"], f"{what}.vertex", fail)
        if not 0 <= v < mesh.n_vertices:
            raise fail(f"{what}: unknown vertex {v} (the mesh has vertices 0..."
                       f"{mesh.n_vertices - 1})")
        return point_at_vertex(mesh, v)
    if keys == {"edge", "t"}:
        e, t = p["edge"], p["t"]
        if not (isinstance(e, list) and len(e) == 2 and all(type(x) is int for x in e)):
            raise fail(f"{what}.edge must be two vertex ids, got {e!r}")
        if type(t) not in (int, float) or not 0.0 <= t <= 1.0:
            raise fail(f"{what}.t must be a number in [0, 1], got {t!r}")
        try:
            return point_on_edge(mesh, e[0], e[1], float(t))
        except KeyError:
            raise fail(f"{what}: vertices {e[0]} and {e[1]} are not joined by an edge") \
                from None
    raise fail(f"{what} has keys {sorted(keys)}; use {{face, bary}}, {{vertex}} or "
               "{edge, t}")
