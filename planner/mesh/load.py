"""Mesh files → a validated ``planner.mesh.Mesh``.

* Formats: OBJ, PLY, STL, OFF, read by trimesh with ``process=False`` (trimesh neither merges
  nor reorders anything); polygons arrive fan-triangulated by trimesh's readers.
* Duplicate vertices are then merged by us: vertices closer than ``MERGE_TOLERANCE`` × the
  bounding-box diagonal become one (the smallest id survives; ids keep their file order). This
  rejoins vertices a reader split at UV or normal seams and STL's per-face vertex copies.
  Vertices no face uses are dropped. Vertex ids printed by ``knit-station mesh`` are the ids after
  this step, so they are the ones ``--end-vertex`` and constraint files refer to.
* Units: the planner works in millimetres; ``scale`` multiplies every coordinate (e.g. 10 for a
  file in centimetres) after merging, so the tolerance is independent of it.
* The result is checked by ``planner.mesh.validate`` before ``build_mesh`` sees it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from planner.mesh.record import Mesh, build_mesh
from planner.mesh.textcheck import first_bad_line
from planner.mesh.tolerances import MERGE_TOLERANCE
from planner.mesh.validate import (
    EmptyMeshError,
    MeshError,
    MeshFormatError,
    check_magnitude,
    validate_triangles,
)

FORMATS = ("obj", "ply", "stl", "off")


@dataclass(frozen=True)
class Triangles:
    """A triangle list as read from a file, before validation."""

    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3)
    merged: int = 0  # duplicate vertices merged away
    dropped: int = 0  # unreferenced vertices dropped


def read_triangles(path: str | Path) -> Triangles:
    """Read a mesh file into raw triangles (no merging). Raises ``MeshFormatError`` or
    ``EmptyMeshError``."""
    import trimesh  # heavy import, only when a file is read

    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    if ext not in FORMATS:
        raise MeshFormatError(f"{p}: unsupported mesh format '.{ext}'; use one of "
                              + ", ".join("." + f for f in FORMATS))
    if not p.is_file():
        raise MeshFormatError(f"{p}: no such file")
    if p.stat().st_size == 0:
        raise EmptyMeshError(f"{p}: the file is empty")
    try:
        with _trimesh_quiet():
            tm = trimesh.load(str(p), file_type=ext, process=False, force="mesh")
    except ImportError:  # trimesh's text fallback for undecodable bytes
        raise _unreadable(p, ext, "the file is neither a valid binary nor a text file of that "
                          "format") from None
    except Exception as exc:  # trimesh raises many kinds for malformed files
        raise _unreadable(p, ext, str(exc)) from None
    try:
        vertices = np.asarray(getattr(tm, "vertices", np.empty((0, 3))), dtype=float)
        faces = np.asarray(getattr(tm, "faces", np.empty((0, 3))), dtype=np.int64)
    except (ValueError, TypeError, OverflowError) as exc:  # ragged rows, ids past int64
        raise _unreadable(p, ext, f"vertex or face rows are not numbers ({exc})") from None
    if vertices.size and (vertices.ndim != 2 or vertices.shape[1] != 3):
        raise _unreadable(p, ext, "vertices must have 3 coordinates each; the reader found an "
                          f"array of shape {vertices.shape} (a vertex line with fewer or more "
                          "numbers?)")
    if faces.size and (faces.ndim != 2 or faces.shape[1] != 3):
        raise _unreadable(p, ext, f"faces came out with shape {faces.shape}, not triangles")
    vertices, faces = vertices.reshape(-1, 3), faces.reshape(-1, 3)
    if len(faces) == 0:
        bad = _bad_line(p, ext)
        if bad is not None:
            raise bad
        raise EmptyMeshError(f"{p}: no faces could be read as .{ext} ({len(vertices)} vertices);"
                             " the file is not a surface mesh of that format or is damaged")
    return Triangles(vertices, faces)


def _bad_line(p: Path, ext: str) -> MeshFormatError | None:
    """The error naming the first damaged line of a text mesh, if one can be found."""
    try:
        found = first_bad_line(p.read_bytes(), ext)
    except OSError:
        return None
    if found is None:
        return None
    line, problem = found
    return MeshFormatError(f"{p}:{line}: cannot read as .{ext}: {problem}")


def _unreadable(p: Path, ext: str, detail: str) -> MeshFormatError:
    """Where the file is damaged when that can be found, else the reader's own words; both
    say what to do."""
    return _bad_line(p, ext) or MeshFormatError(
        f"{p}: cannot read as .{ext}: {detail}; the file is damaged or not a .{ext}: export "
        "it again from the modeller")


@contextmanager
def _trimesh_quiet() -> Iterator[None]:
    """trimesh logs its own recoveries (e.g. "failed to extract face_normals") as warnings with
    a traceback, which Python prints on stderr in front of the operator; the planner computes
    its own normals and reports a file it cannot use as one line, so they are muted while a
    file is read, and so are numpy's warnings about the NaNs trimesh makes of damaged rows
    (validation names those rows)."""
    log = logging.getLogger("trimesh")
    old = log.level
    log.setLevel(logging.CRITICAL)
    try:
        with np.errstate(all="ignore"):
            yield
    finally:
        log.setLevel(old)


def merge_vertices(tri: Triangles, tolerance: float = MERGE_TOLERANCE) -> Triangles:
    """Merge vertices closer than ``tolerance`` × bbox diagonal and drop unreferenced ones.
    Non-finite coordinates are left alone (validation reports them)."""
    V, F = tri.vertices, tri.faces
    n = len(V)
    finite = np.isfinite(V).all(axis=1)
    rep = np.arange(n)
    if finite.sum() > 1:
        idx = np.nonzero(finite)[0]
        diag = float(np.linalg.norm(V[idx].max(0) - V[idx].min(0)))
        pairs = cKDTree(V[idx]).query_pairs(tolerance * diag, output_type="ndarray")
        if len(pairs):
            a, b = idx[pairs[:, 0]], idx[pairs[:, 1]]
            g = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
            _, label = connected_components(g, directed=False)
            smallest = np.full(label.max() + 1, n)
            np.minimum.at(smallest, label, np.arange(n))
            rep = smallest[label]
    F = rep[F] if len(F) and F.min() >= 0 and F.max() < n else F
    used = np.zeros(n, dtype=bool)
    inside = (F >= 0) & (F < n)
    used[F[inside]] = True
    keep = np.nonzero(used)[0]
    new_id = np.full(n, -1, dtype=np.int64)
    new_id[keep] = np.arange(len(keep))
    F = np.where(inside, new_id[np.clip(F, 0, n - 1)], F)
    merged = int(np.count_nonzero(rep != np.arange(n)))
    return Triangles(V[keep], F, merged, n - len(keep) - merged)


def load_mesh(path: str | Path, *, scale: float = 1.0,
              merge_tolerance: float = MERGE_TOLERANCE) -> Mesh:
    """Read, merge, scale and validate a mesh file (OBJ/PLY/STL/OFF) into a ``Mesh``.
    Raises a ``MeshError`` subclass naming the problem."""
    if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
        raise MeshError(f"scale {scale!r} is not a positive number (mesh units → millimetres)")
    raw = read_triangles(path)
    # before merging: the neighbour search squares distances, which overflow near 1e154
    check_magnitude(raw.vertices, str(path), "mesh units")
    tri = merge_vertices(raw, merge_tolerance)
    vertices = tri.vertices * float(scale)
    validate_triangles(vertices, tri.faces, source=str(path))
    return build_mesh(vertices, tri.faces)
