"""One sparse equality system per form: ``A σ + C k = b``.

* ``σ ∈ R^E`` is the 1-form on canonical edges, ``k ∈ Z^K`` the integer unknowns. An integer
  enters its single row as ``−P`` (``C[row, col] = −P``), so a row reads
  ``a·σ = b_row + P k``.
* Rows: one ``d1σ_f = P·index_f`` row per face (index 0 off the singular faces, or a free
  integer), then every record's rows in the order given. ``row_labels[r]`` names the entry a
  row came from; ``integer_labels[j]`` names the integer.
* ``compile_system`` validates every entry against the mesh and raises ``ConstraintError`` with
  the entry's label; contradictions between rows are found when the system is solved
  (``planner.solve``), since they are a property of the whole system.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from planner.constraints.errors import ConstraintError
from planner.constraints.paths import PathFinder, edge_path_row
from planner.constraints.points import (
    SurfacePoint,
    bary_in,
    face_difference,
    faces_holding,
    is_barycentre,
    support,
)
from planner.constraints.records import (
    FORMS,
    BoundaryAlignment,
    BoundaryTight,
    Constraint,
    FaceIndex,
    Path,
    PointPath,
    Polyline,
    VertexPath,
    WaleClosure,
)
from planner.constraints.tolerances import BARY_SUM_TOL, NEGATIVE_BARY_SLACK, ZERO_COEFFICIENT
from planner.mesh.record import BoundaryLoop, Mesh


@dataclass(frozen=True)
class ConstraintSet:
    """The user's constraints for both forms plus the automatic ones: boundary alignment and
    boundary-tight paths (course), wale closure (wale), each switchable. ``root_loop`` is the
    boundary where the course texture is 0 (placement paths start there by default);
    ``root_loop_given`` says that the constraints file chose it (``[options] root_loop``), so a
    caller's default (``rooted_at``) must not override it."""

    entries: tuple[Constraint, ...] = ()
    root_loop: int = 0
    boundary_alignment: bool = True
    boundary_tight: bool = True
    wale_closure: bool = True
    source: str = ""
    root_loop_given: bool = False

    def rooted_at(self, loop: int) -> ConstraintSet:
        """This set rooted on ``loop``, unless the file already chose the root loop."""
        return self if self.root_loop_given else replace(self, root_loop=loop)

    def for_form(self, form: str) -> list[Constraint]:
        out: list[Constraint] = [c for c in self.entries if c.form == form]
        if form == "course":
            if self.boundary_alignment:
                out.append(BoundaryAlignment())
            if self.boundary_tight:
                out.append(BoundaryTight(self.root_loop))
        elif self.wale_closure:
            out.append(WaleClosure())
        return out


@dataclass(frozen=True)
class EqualitySystem:
    """``A σ + C k = b`` for one form (module docstring)."""

    form: str
    period: float
    A: sp.csr_matrix  # (R, E)
    C: sp.csr_matrix  # (R, K)
    b: np.ndarray  # (R,)
    row_labels: tuple[str, ...]
    integer_labels: tuple[str, ...]
    integer_rows: np.ndarray  # (K,) the row each integer appears in
    integer_faces: np.ndarray  # (K,) face of a free face index, −1 for other integers
    face_index: np.ndarray  # (F,) given indices (0 where none or free)
    singular_faces: np.ndarray  # faces with a non-zero or free index
    fixed: dict[str, int] = field(default_factory=dict)  # integers moved into b (fix_integers)

    @property
    def n_rows(self) -> int:
        return self.A.shape[0]

    @property
    def n_integers(self) -> int:
        return self.C.shape[1]

    def residual(self, sigma: np.ndarray, k: np.ndarray | None = None) -> np.ndarray:
        """``A σ + C k − b`` per row."""
        r = self.A @ sigma - self.b
        if k is not None and self.n_integers:
            r = r + self.C @ np.asarray(k, dtype=float)
        return r

    def fix_integers(self, values: dict[int, int]) -> EqualitySystem:
        """The same system with integer columns ``{col: value}`` moved into ``b`` (for rounding
        strategies that fix integers a few at a time)."""
        cols = np.array(sorted(values), dtype=np.int64)
        vals = np.array([values[c] for c in cols], dtype=float)
        keep = np.setdiff1d(np.arange(self.n_integers), cols)
        b = self.b - (self.C[:, cols] @ vals if len(cols) else 0.0)
        fixed = dict(self.fixed)
        fixed.update({self.integer_labels[c]: int(values[c]) for c in cols})
        return replace(self, C=self.C[:, keep].tocsr(), b=np.asarray(b, dtype=float),
                       integer_labels=tuple(self.integer_labels[c] for c in keep),
                       integer_rows=self.integer_rows[keep],
                       integer_faces=self.integer_faces[keep], fixed=fixed)


class SystemBuilder:
    """Collects rows while the records compile; validates ids, points and paths."""

    def __init__(self, mesh: Mesh, form: str, period: float, face_entries: Sequence[FaceIndex],
                 root_loop: int = 0, source: str = ""):
        self.mesh = mesh
        self.form = form
        self.period = float(period)
        self.source = source
        self.finder = PathFinder(mesh)
        self._edges: list[np.ndarray] = []
        self._coefs: list[np.ndarray] = []
        self._rhs: list[float] = []
        self.labels: list[str] = []
        self.integer_labels: list[str] = []
        self.integer_rows: list[int] = []
        self.integer_faces: list[int] = []
        self.face_index = np.zeros(mesh.n_faces, dtype=np.int64)
        self.free: set[int] = set()
        self._face_entries(face_entries)
        self.singular = set(self.free) | set(int(f) for f in np.nonzero(self.face_index)[0])
        self.root_loop = root_loop
        self.tight = False  # boundary-tight rows present (non-root loops at α ≡ P/2)
        if mesh.loops:
            self.loops((root_loop,), "root_loop")

    # -- validation helpers -------------------------------------------------------------------
    def error(self, label: str, message: str) -> ConstraintError:
        where = f"{self.source}: " if self.source else ""
        return ConstraintError(f"{where}{label} ({self.form}): {message}")

    def check_face(self, f: int, label: str) -> None:
        if not (isinstance(f, int | np.integer) and 0 <= f < self.mesh.n_faces):
            raise self.error(label, f"unknown face {f!r} (the mesh has faces 0..."
                                    f"{self.mesh.n_faces - 1})")

    def check_vertex(self, v: int, label: str) -> None:
        if not (isinstance(v, int | np.integer) and 0 <= v < self.mesh.n_vertices):
            raise self.error(label, f"unknown vertex {v!r} (the mesh has vertices 0..."
                                    f"{self.mesh.n_vertices - 1})")

    def check_point(self, p: SurfacePoint, label: str) -> None:
        self.check_face(p.face, label)
        b = np.asarray(p.bary, dtype=float)
        if b.shape != (3,) or not np.all(np.isfinite(b)) or np.any(b < -NEGATIVE_BARY_SLACK) \
                or abs(b.sum() - 1.0) > BARY_SUM_TOL:
            raise self.error(label, f"barycentric coordinates {list(p.bary)} on face {p.face} "
                                    "must be three numbers ≥ 0 that sum to 1")

    def loops(self, ids: Iterable[int] | None, label: str) -> list[BoundaryLoop]:
        if ids is None:
            return list(self.mesh.loops)
        known = {lp.id: lp for lp in self.mesh.loops}
        out = []
        for i in ids:
            if i not in known:
                have = ", ".join(str(k) for k in known) or "none: the mesh is closed"
                raise self.error(label, f"unknown boundary loop {i!r} (loops: {have}; "
                                        "`knit-station mesh MESH` lists them)")
            out.append(known[i])
        return out

    # -- rows -----------------------------------------------------------------------------------
    def add_row(self, edges: Sequence[int] | np.ndarray, coefs: Sequence[float] | np.ndarray,
                rhs: float, label: str, integer: str | None = None) -> int:
        edges = np.asarray(edges, dtype=np.int64)
        coefs = np.asarray(coefs, dtype=float)
        if not np.any(np.abs(np.bincount(edges, coefs, minlength=1)) > ZERO_COEFFICIENT):
            raise self.error(label.split(":")[0], "the constraint's path has zero length (its "
                             "ends coincide, or the point lies on the root boundary), so the "
                             "row says nothing or cannot hold; move the point or drop the entry")
        self._edges.append(edges)
        self._coefs.append(coefs)
        self._rhs.append(float(rhs))
        self.labels.append(label)
        if integer is not None:
            self.integer_labels.append(integer)
            self.integer_rows.append(len(self.labels) - 1)
            self.integer_faces.append(-1)
        return len(self.labels) - 1

    def _face_entries(self, entries: Sequence[FaceIndex]) -> None:
        seen: dict[int, str] = {}
        for c in entries:
            c.compile(self)
            f = int(c.face)
            if f in seen:
                raise self.error(c.label, f"face {f} already has a stripe index (from "
                                          f"{seen[f]}); give each face one index")
            seen[f] = c.label
            if c.index is None:
                self.free.add(f)
            elif isinstance(c.index, int | np.integer) and not isinstance(c.index, bool):
                self.face_index[f] = int(c.index)
            else:
                raise self.error(c.label, f"index {c.index!r} is not an integer (or \"free\")")
        self._face_labels = seen

    def face_rows(self) -> None:
        m = self.mesh
        P = self.period
        for f in range(m.n_faces):
            k = int(self.face_index[f])
            if f in self.free:
                lab = f"{self._face_labels[f]}: face {f}: d1σ = P·k (free)"
            elif f in self._face_labels:
                lab = f"{self._face_labels[f]}: face {f}: d1σ = P·({k:+d})"
            else:
                lab = f"face {f}: d1σ = 0"
            self._edges.append(m.face_edges[f])
            self._coefs.append(m.face_signs[f].astype(float))
            self._rhs.append(P * k)
            self.labels.append(lab)
            if f in self.free:
                self.integer_labels.append(f"face {f} index")
                self.integer_rows.append(len(self.labels) - 1)
                self.integer_faces.append(f)

    def vertex_path_row(self, vertices: Sequence[int], label: str, closed: bool = False
                        ) -> tuple[np.ndarray, np.ndarray]:
        if len(vertices) < (3 if closed else 2):
            raise self.error(label, f"a {'cycle' if closed else 'path'} needs at least "
                                    f"{3 if closed else 2} vertices, got {list(vertices)}")
        for v in vertices:
            self.check_vertex(v, label)
        return edge_path_row(self.mesh, self.finder.through(vertices, closed=closed))

    def path_row(self, path: Path, label: str) -> tuple[np.ndarray, np.ndarray]:
        if isinstance(path, VertexPath):
            return self.vertex_path_row(path.vertices, label)
        if isinstance(path, PointPath):
            return self.point_path_row(path.start, path.end, label)
        rows = self.polyline_rows(path, label)
        return (np.concatenate([e for e, _ in rows]), np.concatenate([c for _, c in rows]))

    def _regular_face(self, p: SurfacePoint, label: str, what: str) -> int:
        faces = [f for f in faces_holding(self.mesh, p) if f not in self.singular]
        if not faces:
            raise self.error(label, f"{what} lies inside singular face {p.face}, where the "
                                    "stripe texture is not linear; move it out of the face")
        return faces[0]

    def _corner_segment(self, p: SurfacePoint, label: str, what: str, to_corner: bool,
                        allow_singular: bool = False) -> tuple[int, np.ndarray, np.ndarray]:
        """(corner vertex, row) for the in-face segment between p and its nearest corner."""
        sup = support(self.mesh, p)
        if len(sup) == 1:
            return sup[0], np.zeros(0, dtype=np.int64), np.zeros(0)
        if allow_singular:
            regular = [f for f in faces_holding(self.mesh, p) if f not in self.singular]
            face = regular[0] if regular else p.face
        else:
            face = self._regular_face(p, label, what)
        b = bary_in(self.mesh, p, face)
        singular = face in self.singular
        if singular and is_barycentre(b):
            raise self.error(label, f"{what} is the barycentre of singular face {face}, where "
                                    "the stripe texture is undefined; move it off the centre")
        m = int(np.argmax(b))
        corner = np.eye(3)[m]
        a, c = (b, corner) if to_corner else (corner, b)
        edges, coefs = face_difference(self.mesh, face, a, c, singular)
        return int(self.mesh.faces[face, m]), edges, coefs

    def point_path_row(self, start: SurfacePoint, end: SurfacePoint, label: str
                       ) -> tuple[np.ndarray, np.ndarray]:
        self.check_point(start, label)
        self.check_point(end, label)
        common = [f for f in faces_holding(self.mesh, start)
                  if f in set(faces_holding(self.mesh, end)) and f not in self.singular]
        if common:
            f = common[0]
            return face_difference(self.mesh, f, bary_in(self.mesh, start, f),
                                   bary_in(self.mesh, end, f))
        c0, e0, k0 = self._corner_segment(start, label, "the start point", to_corner=True)
        c1, e1, k1 = self._corner_segment(end, label, "the end point", to_corner=False)
        em, km = edge_path_row(self.mesh, self.finder.between(c0, c1))
        return np.concatenate([e0, em, e1]), np.concatenate([k0, km, k1])

    def placement_row(self, point: SurfacePoint, from_loop: int | None, label: str
                      ) -> tuple[np.ndarray, np.ndarray]:
        self.check_point(point, label)
        (loop,) = self.loops((self.root_loop if from_loop is None else from_loop,), label)
        sup = support(self.mesh, point)
        on_loop = set(sup) <= set(int(v) for v in loop.vertices) and (
            len(sup) == 1 or (len(sup) == 2 and self.mesh.edge_id(*sup)[0] in set(loop.edges)))
        if on_loop:
            raise self.error(label, f"the point lies on boundary loop {loop.id}, where the "
                                    "course texture is 0 (aligned boundary), so no stripe centre "
                                    "can pass through it; move the point into the surface")
        if len(sup) == 1:
            path = self.finder.between_sets(loop.vertices, sup)
            return edge_path_row(self.mesh, path)
        corner, e1, k1 = self._corner_segment(point, label, "the point", to_corner=False,
                                              allow_singular=True)
        path = self.finder.between_sets(loop.vertices, [corner])
        e0, k0 = edge_path_row(self.mesh, path)
        return np.concatenate([e0, e1]), np.concatenate([k0, k1])

    def polyline_rows(self, line: Polyline, label: str) -> list[tuple[np.ndarray, np.ndarray]]:
        pts = line.points
        if len(pts) < 2:
            raise self.error(label, f"a polyline needs at least 2 points, got {len(pts)}")
        rows = []
        for i, (p, q) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
            self.check_point(p, f"{label} point {i}")
            self.check_point(q, f"{label} point {i + 1}")
            fq = set(faces_holding(self.mesh, q))
            common = [f for f in faces_holding(self.mesh, p) if f in fq]
            if not common:
                raise self.error(label, f"points {i} and {i + 1} do not lie in a common face; "
                                        "add the crossing points on the edges between them")
            regular = [f for f in common if f not in self.singular]
            if not regular:
                raise self.error(label, f"segment {i} runs through singular face {common[0]}, "
                                        "where the stripe texture is not linear; route the "
                                        "polyline around that face")
            f = regular[0]
            rows.append(face_difference(self.mesh, f, bary_in(self.mesh, p, f),
                                        bary_in(self.mesh, q, f)))
        return rows

    def build(self) -> EqualitySystem:
        R = len(self.labels)
        counts = [len(e) for e in self._edges]
        rows = np.repeat(np.arange(R), counts)
        A = sp.csr_matrix((np.concatenate(self._coefs), (rows, np.concatenate(self._edges))),
                          shape=(R, self.mesh.n_edges))
        A.sum_duplicates()
        A.eliminate_zeros()
        K = len(self.integer_labels)
        C = sp.csr_matrix((np.full(K, -self.period), (np.array(self.integer_rows, dtype=np.int64),
                                                      np.arange(K))), shape=(R, K))
        return EqualitySystem(
            form=self.form, period=self.period, A=A, C=C, b=np.array(self._rhs),
            row_labels=tuple(self.labels), integer_labels=tuple(self.integer_labels),
            integer_rows=np.array(self.integer_rows, dtype=np.int64),
            integer_faces=np.array(self.integer_faces, dtype=np.int64),
            face_index=self.face_index.copy(),
            singular_faces=np.array(sorted(self.singular), dtype=np.int64))


def compile_system(mesh: Mesh, constraints: ConstraintSet | Sequence[Constraint], form: str,
                   period: float) -> EqualitySystem:
    """Compile the constraints of one form (``"course"`` or ``"wale"``) with period ``period``
    (a length in mesh units). A bare sequence of records gets no automatic constraints."""
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    if not (np.isfinite(period) and period > 0):
        raise ConstraintError(f"the {form} period {period!r} must be a positive length")
    cset = (constraints if isinstance(constraints, ConstraintSet)
            else ConstraintSet(tuple(constraints), boundary_alignment=False,
                               boundary_tight=False, wale_closure=False))
    entries = cset.for_form(form)
    faces = [c for c in entries if isinstance(c, FaceIndex)]
    sb = SystemBuilder(mesh, form, period, faces, cset.root_loop, cset.source)
    sb.tight = any(isinstance(c, BoundaryTight) and c.root_loop in (None, cset.root_loop)
                   for c in entries)
    sb.face_rows()
    for c in entries:
        if not isinstance(c, FaceIndex):
            c.compile(sb)
    _check_index_sum(sb, entries)
    return sb.build()


def _check_index_sum(sb: SystemBuilder, entries: Sequence[Constraint]) -> None:
    """Stokes (Theorem 3.1, corrected sign): ``Σ_f P k_f = Σ_loops ∮σ``. With σ = 0 on every
    boundary edge the fixed indices must sum to 0: say so plainly instead of a generic
    contradiction spread over every face row."""
    aligned = any(isinstance(c, BoundaryAlignment) and c.loops is None for c in entries)
    total = int(sb.face_index.sum())
    if aligned and sb.mesh.loops and not sb.free and total != 0:
        named = [f"{sb._face_labels[int(f)]} ({int(sb.face_index[f]):+d})"
                 for f in np.nonzero(sb.face_index)[0]]
        raise sb.error("face_index", f"the stripe indices sum to {total:+d}, but with boundary "
                       "alignment on every loop Stokes' theorem requires them to sum to 0 "
                       f"(pair each +1 with a −1); indices: {', '.join(named)}")

