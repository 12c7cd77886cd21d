"""Checks that a triangle soup can become a ``planner.mesh.Mesh`` the planner can knit.

Each failure raises a specific ``MeshError`` subclass whose message says what is wrong, where
(vertex / edge / face ids, at most ``SHOW`` of them) and how to fix it. Checks, in order:

1. ``EmptyMeshError``: no vertices or no faces.
2. ``DegenerateGeometryError``: NaN/inf coordinates or beyond ±``MAX_COORDINATE``, face
   indices out of range, a face that uses a vertex twice, or a face whose area is
   ≤ ``AREA_TOLERANCE`` · (bounding-box diagonal)².
3. ``NonManifoldError``: an edge shared by more than two faces, or a vertex whose faces do not
   form one fan (a pinch; this also covers a vertex on two boundary loops).
4. ``OrientationError``: two faces that traverse their shared edge in the same direction.
5. ``ComponentError``: more than one connected piece.
6. ``NoBoundaryError``: a closed surface (nowhere to start or end knitting).
7. ``TopologyError``: genus > 0 (handles need extra period constraints the planner lacks).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from planner.errors import InputError
from planner.mesh.tolerances import AREA_TOLERANCE
from planner.text import plural

#: Largest coordinate accepted (1000 km in mm): far past any garment, far below overflow.
MAX_COORDINATE = 1e9
SHOW = 5


class MeshError(InputError):
    """A mesh file cannot be used by the planner."""


class MeshFormatError(MeshError):
    """The file is missing, of an unsupported type, or cannot be parsed."""


class EmptyMeshError(MeshError):
    """The file holds no triangles."""


class DegenerateGeometryError(MeshError):
    """NaN/inf coordinates, bad indices or zero-area faces."""


class NonManifoldError(MeshError):
    """An edge with more than two faces or a vertex whose faces are not one fan."""


class OrientationError(MeshError):
    """Neighbouring faces disagree on the orientation."""


class ComponentError(MeshError):
    """More than one connected piece."""


class NoBoundaryError(MeshError):
    """A closed surface: knitting needs at least one opening."""


class TopologyError(MeshError):
    """A surface with handles (genus > 0)."""


def _ids(items, what: str) -> str:
    """``'faces 3, 7 and 2 more'`` / ``'face 3'`` (``what`` is the plural; singular drops 's')."""
    items = list(items)
    if len(items) == 1:
        what = what[:-4] + "ex" if what.endswith("ices") else what[:-1]
    shown = ", ".join(str(i) for i in items[:SHOW])
    more = f" and {len(items) - SHOW} more" if len(items) > SHOW else ""
    return f"{what} {shown}{more}"


def validate_triangles(vertices: np.ndarray, faces: np.ndarray, *, source: str = "mesh") -> None:
    """Raise the first ``MeshError`` that applies to this (V,3) / (F,3) triangle list."""
    V = np.asarray(vertices, dtype=float).reshape(-1, 3)
    F = np.asarray(faces).reshape(-1, 3)
    if len(V) == 0 or len(F) == 0:
        raise EmptyMeshError(f"{source}: no triangles ({len(V)} vertices, {len(F)} faces); "
                             "export the surface as triangles or polygons")
    _check_geometry(V, F, source)
    _check_edges(F, source)
    _check_fans(F, len(V), source)
    _check_components(F, len(V), source)
    _check_boundary_and_genus(F, source)


def check_magnitude(V: np.ndarray, source: str, unit: str = "mm") -> None:
    """Refuse coordinates beyond ±``MAX_COORDINATE``: a garment is metres at most, and squared
    lengths of larger values overflow (a damaged number such as 1e308, or a wrong unit)."""
    with np.errstate(invalid="ignore"):
        big = np.nonzero((np.abs(V) > MAX_COORDINATE).any(axis=1))[0]
    if len(big):
        value = float(np.abs(V[big[0]]).max())
        raise DegenerateGeometryError(
            f"{source}: coordinates beyond ±{MAX_COORDINATE:g} {unit} at "
            f"{_ids(big, 'vertices')} (e.g. {value:g}); the file is damaged or not in "
            "millimetres (convert with --scale)")


def _check_geometry(V: np.ndarray, F: np.ndarray, source: str) -> None:
    bad_v = np.nonzero(~np.isfinite(V).all(axis=1))[0]
    if len(bad_v):
        raise DegenerateGeometryError(f"{source}: NaN or infinite coordinates at "
                                      f"{_ids(bad_v, 'vertices')}; fix or remove them in the "
                                      "modeller")
    check_magnitude(V, source)
    out = np.nonzero(((F < 0) | (F >= len(V))).any(axis=1))[0]
    if len(out):
        raise DegenerateGeometryError(f"{source}: vertex ids out of range (0..{len(V) - 1}) "
                                      f"in {_ids(out, 'faces')}")
    rep = np.nonzero((F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0]))[0]
    if len(rep):
        raise DegenerateGeometryError(
            f"{source}: collapsed triangles (a vertex used twice, e.g. after merging duplicate "
            f"vertices) at {_ids(rep, 'faces')}; remove them or clean up the mesh")
    x = V[F]
    area = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    flat = np.nonzero(area <= AREA_TOLERANCE * diag * diag)[0]
    if len(flat):
        raise DegenerateGeometryError(
            f"{source}: zero-area triangles (collinear corners) at {_ids(flat, 'faces')}; "
            "remove them or remesh")


def _directed_edges(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return F.reshape(-1), F[:, [1, 2, 0]].reshape(-1)


def _check_edges(F: np.ndarray, source: str) -> None:
    tails, heads = _directed_edges(F)
    lo, hi = np.minimum(tails, heads), np.maximum(tails, heads)
    und, inv, cnt = np.unique(np.column_stack([lo, hi]), axis=0, return_inverse=True,
                              return_counts=True)
    inv = inv.reshape(-1)
    many = np.nonzero(cnt > 2)[0]
    if len(many):
        pairs = [f"{a}-{b} ({c} faces)" for (a, b), c in zip(und[many], cnt[many], strict=True)]
        raise NonManifoldError(
            f"{source}: not triangle-manifold: {_ids(pairs, 'edges')}; each edge may border at "
            "most two faces: split the surface there or remove the extra faces")
    directed, dcnt = np.unique(np.column_stack([tails, heads]), axis=0, return_counts=True)
    twice = directed[dcnt > 1]
    if len(twice):
        n = int(max(tails.max(), heads.max())) + 1
        bad = np.isin(tails.astype(np.int64) * n + heads,
                      twice[:SHOW, 0].astype(np.int64) * n + twice[:SHOW, 1])
        faces = np.unique(np.nonzero(bad)[0] // 3)
        pairs = [f"{a}-{b}" for a, b in twice]
        raise OrientationError(
            f"{source}: inconsistent orientation: both faces run the same way along "
            f"{_ids(pairs, 'edges')} ({_ids(faces, 'faces')}); make the face normals "
            "consistent (e.g. 'recalculate normals outside' in the modeller)")


def _check_fans(F: np.ndarray, n_vertices: int, source: str) -> None:
    """Each vertex's corners must be one component when joined across shared edges."""
    nF = len(F)
    tails, heads = _directed_edges(F)
    corner = np.arange(3 * nF)
    # corner id of (face, vertex): the face's corner m holds F[f, m]
    nxt_corner = 3 * (corner // 3) + (corner % 3 + 1) % 3
    # a half-edge t→h of face f is matched by h→t of face g; join corners at t and at h
    key = tails.astype(np.int64) * n_vertices + heads
    rkey = heads.astype(np.int64) * n_vertices + tails
    order = np.argsort(key)
    pos = np.searchsorted(key[order], rkey)
    pos = np.minimum(pos, len(key) - 1)
    match = order[pos]
    has = key[match] == rkey
    c, g = corner[has], match[has]
    # corner c (vertex tails[c]) ~ corner nxt(g) (vertex heads[g] == tails[c]); likewise the heads
    a = np.r_[c, nxt_corner[c]]
    b = np.r_[nxt_corner[g], g]
    graph = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(3 * nF, 3 * nF))
    _, label = connected_components(graph, directed=False)
    pairs = np.unique(np.column_stack([F.reshape(-1), label]), axis=0)
    fans = np.bincount(pairs[:, 0], minlength=n_vertices)
    pinched = np.nonzero(fans > 1)[0]
    if len(pinched):
        raise NonManifoldError(
            f"{source}: not triangle-manifold: separate fans of faces meet at "
            f"{_ids(pinched, 'vertices')} (pinch points, e.g. two openings touching); split "
            "the vertex or separate the openings")


def _check_components(F: np.ndarray, n_vertices: int, source: str) -> None:
    used = np.unique(F)
    a = np.r_[F[:, 0], F[:, 1]]
    b = np.r_[F[:, 1], F[:, 2]]
    graph = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n_vertices, n_vertices))
    _, label = connected_components(graph, directed=False)
    comps, sizes = np.unique(label[F[:, 0]], return_counts=True)
    if len(comps) > 1 or len(used) < n_vertices:
        if len(comps) == 1:
            loose = np.setdiff1d(np.arange(n_vertices), used)
            raise ComponentError(f"{source}: loose {_ids(loose, 'vertices')} (used by no "
                                 "face); remove them")
        desc = ", ".join(f"{s} faces" for s in sorted(sizes, reverse=True)[:SHOW])
        raise ComponentError(
            f"{source}: {len(comps)} separate pieces ({desc}); the planner knits one piece: "
            "keep the piece you want (e.g. the largest) or join them in the modeller")


def _check_boundary_and_genus(F: np.ndarray, source: str) -> None:
    tails, heads = _directed_edges(F)
    und, cnt = np.unique(np.column_stack([np.minimum(tails, heads), np.maximum(tails, heads)]),
                         axis=0, return_counts=True)
    boundary = und[cnt == 1]
    if len(boundary) == 0:
        raise NoBoundaryError(
            f"{source}: the surface is closed (no boundary loop), so there is nowhere to start "
            "or end the knit; open it where knitting starts, e.g. delete the faces below a plane "
            "near the base (as derived/bunny-open-base.obj was cut from bunny-autoknit-closed"
            ".obj), and again where it ends if it has more openings")
    n_used = len(np.unique(F))
    # boundary components = cycles of boundary edges (each boundary vertex lies on one loop)
    bv = np.unique(boundary)
    idx = np.searchsorted(bv, boundary)
    g = sp.coo_matrix((np.ones(len(idx)), (idx[:, 0], idx[:, 1])), shape=(len(bv), len(bv)))
    n_loops, _ = connected_components(g, directed=False)
    chi = n_used - len(und) + len(F)
    genus = (2 - n_loops - chi) // 2
    if genus > 0:
        raise TopologyError(
            f"{source}: the surface has {plural(genus, 'handle')} (genus {genus}, "
            f"{plural(n_loops, 'boundary loop')}); the planner supports genus-0 surfaces "
            "(tubes, caps, branching tubes): cut each handle open in the modeller")
