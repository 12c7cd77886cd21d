"""Constraint records (paper §3.2, §4.1). Each compiles to rows of ``A σ + C k = b``.

``form`` is ``"course"`` (σ_c, period P_c) or ``"wale"`` (σ_w, period P_w). ``name`` labels the
rows in residual reports and error messages (the file loader fills in ``kind[i]``). Integers
``k`` enter a row as ``−P·k``; a record that owns an integer adds one column of C.
Paths are given by vertex ids (``VertexPath``), by two surface points (``PointPath``), or by a
polyline of surface points whose consecutive points share a face (``Polyline``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from planner.constraints.points import SurfacePoint

if TYPE_CHECKING:  # the builder imports this module
    from planner.constraints.system import SystemBuilder

Form = Literal["course", "wale"]
FORMS: tuple[str, ...] = ("course", "wale")


@dataclass(frozen=True)
class VertexPath:
    """Mesh vertices in order; non-neighbours are joined by shortest edge paths."""

    vertices: tuple[int, ...]


@dataclass(frozen=True)
class PointPath:
    """From one surface point to another (in-face segments + a shortest edge path)."""

    start: SurfacePoint
    end: SurfacePoint


@dataclass(frozen=True)
class Polyline:
    """Surface points in order; each consecutive pair lies in a common face."""

    points: tuple[SurfacePoint, ...]


Path = VertexPath | PointPath | Polyline


@dataclass(frozen=True)
class FaceIndex:
    """Stripe index on a face (§3.2.1): ``(d1σ)_f = P·index``. ``index=None`` makes it a free
    integer unknown (a row ``d1σ_f − P k = 0``). Faces with a non-zero or free index are the
    singular faces K; every other face gets ``d1σ_f = 0`` automatically."""

    face: int
    index: int | None
    form: Form = "course"
    name: str = ""

    def compile(self, sb: SystemBuilder) -> None:  # rows come from SystemBuilder.face_rows
        sb.check_face(self.face, self.label)

    @property
    def label(self) -> str:
        return self.name or f"face_index(face {self.face})"


@dataclass(frozen=True)
class BoundaryAlignment:
    """Boundary alignment (4b): ``σ_e = 0`` on every edge of the given loops (all if None), so
    each boundary is a level set. Added to the course form by default."""

    loops: tuple[int, ...] | None = None
    form: Form = "course"
    name: str = "boundary_alignment"

    def compile(self, sb: SystemBuilder) -> None:
        for loop in sb.loops(self.loops, self.label):
            for e in loop.edges:
                sb.add_row([int(e)], [1.0], 0.0, f"{self.label}: loop {loop.id} edge {int(e)}")

    @property
    def label(self) -> str:
        return self.name


@dataclass(frozen=True)
class LevelSet:
    """Level-set constraint (§3.2.3, 4d): ``∫_γ σ = value`` on an open path. Level sets then
    do not cross γ without coming back; ``value = 0`` joins a singular pair without forcing
    the stripes onto γ. In-face segments must avoid singular faces."""

    path: Path
    value: float = 0.0
    form: Form = "course"
    name: str = ""

    def compile(self, sb: SystemBuilder) -> None:
        edges, coefs = sb.path_row(self.path, self.label)
        sb.add_row(edges, coefs, float(self.value), f"{self.label}: ∫γσ = {self.value:g}")

    @property
    def label(self) -> str:
        return self.name or "level_set"


@dataclass(frozen=True)
class HelixElimination:
    """Helix elimination (§3.2.3, Remark 2): ``∮_γ σ = 0`` on a closed vertex cycle. By Stokes a
    cycle separating boundaries forces the enclosed indices to sum to 0, so with fixed indices
    (S1) it is redundant or contradictory; it is meant for free indices (S2)."""

    cycle: VertexPath
    form: Form = "course"
    name: str = ""

    def compile(self, sb: SystemBuilder) -> None:
        edges, coefs = sb.vertex_path_row(self.cycle.vertices, self.label, closed=True)
        sb.add_row(edges, coefs, 0.0, f"{self.label}: ∮γσ = 0")

    @property
    def label(self) -> str:
        return self.name or "helix_elimination"


@dataclass(frozen=True)
class StripePlacement:
    """Stripe placement (§3.2.4, 4f): ``∫_γ σ = P k + P/4`` with a free integer k, on a path from
    boundary loop ``from_loop`` (the root loop if None) to ``point``, so a stripe centre passes
    through the point. The point may lie inside a singular face (Knöppel interpolant), but not
    at its barycentre. Course form only (the wale texture is not constant on a boundary).
    From a loop other than the root the offset is ``−P/4``: boundary-tight stripes put that
    loop at α ≡ P/2, so the point still gets α ≡ P/4 (this needs boundary_tight on)."""

    point: SurfacePoint
    from_loop: int | None = None
    form: Form = "course"
    name: str = ""

    def compile(self, sb: SystemBuilder) -> None:
        if self.form != "course":
            raise sb.error(self.label, "stripe placement applies to the course form only "
                                       "(set form = \"course\")")
        edges, coefs = sb.placement_row(self.point, self.from_loop, self.label)
        if self.from_loop is None or self.from_loop == sb.root_loop:
            sb.add_row(edges, coefs, sb.period / 4.0, f"{self.label}: ∫γσ = Pk + P/4",
                       integer=self.label)
        elif not sb.tight:
            raise sb.error(self.label, f"a placement path from loop {self.from_loop} (not the "
                                       f"root loop {sb.root_loop}) needs boundary_tight = true, "
                                       "which fixes that loop's level; or start at the root")
        else:
            sb.add_row(edges, coefs, -sb.period / 4.0, f"{self.label}: ∫γσ = Pk − P/4 "
                       f"(from loop {self.from_loop} at P/2)", integer=self.label)

    @property
    def label(self) -> str:
        return self.name or "placement"


@dataclass(frozen=True)
class BoundaryTight:
    """Boundary-tight stripes (4e): ``∫_γ σ = P k + P/2`` on N−1 shortest edge paths from the
    root loop to every other loop (each with its own free integer), so with boundary alignment
    every non-root boundary sits at α ≡ P/2. Added to the course form by default."""

    root_loop: int | None = None
    form: Form = "course"
    name: str = "boundary_tight"

    def compile(self, sb: SystemBuilder) -> None:
        root = sb.root_loop if self.root_loop is None else self.root_loop
        (root_loop,) = sb.loops((root,), self.label)
        for loop in sb.mesh.loops:
            if loop.id == root_loop.id:
                continue
            verts = sb.finder.between_sets(root_loop.vertices, loop.vertices)
            edges, coefs = sb.vertex_path_row(verts, self.label)
            lab = f"{self.label}: loop {root_loop.id}→{loop.id}"
            sb.add_row(edges, coefs, sb.period / 2.0, f"{lab}: ∫γσ = Pk + P/2", integer=lab)

    @property
    def label(self) -> str:
        return self.name


@dataclass(frozen=True)
class StripeAlignment:
    """Stripe alignment / brush (§3.2.2, 4g): ``f(p_{i+1}) = f(p_i)`` for each consecutive pair
    of polyline points, so the polyline is a piece of one level set. Each segment lies in a
    common, non-singular face; points may be on edges or inside faces."""

    polyline: Polyline
    form: Form = "course"
    name: str = ""

    def compile(self, sb: SystemBuilder) -> None:
        for i, (edges, coefs) in enumerate(sb.polyline_rows(self.polyline, self.label)):
            sb.add_row(edges, coefs, 0.0, f"{self.label}: segment {i}: f(p{i + 1}) = f(p{i})")

    @property
    def label(self) -> str:
        return self.name or "alignment"


@dataclass(frozen=True)
class WaleClosure:
    """Wale closure (5): ``∮_{(∂M)_i} σ_w = P k_i`` (induced orientation, free integer k_i) on
    every boundary loop except ``skip_loop`` (the last loop if None); Stokes makes the skipped
    one an integer multiple of P too. Added to the wale form by default."""

    skip_loop: int | None = None
    form: Form = "wale"
    name: str = "wale_closure"

    def compile(self, sb: SystemBuilder) -> None:
        if not sb.mesh.loops:
            return
        skip = sb.mesh.loops[-1].id if self.skip_loop is None else self.skip_loop
        sb.loops((skip,), self.label)
        for loop in sb.mesh.loops:
            if loop.id != skip:
                lab = f"{self.label}: loop {loop.id}"
                sb.add_row(loop.edges, loop.signs.astype(float), 0.0, f"{lab}: ∮σ = Pk",
                           integer=lab)

    @property
    def label(self) -> str:
        return self.name


Constraint = (FaceIndex | BoundaryAlignment | LevelSet | HelixElimination | StripePlacement
              | BoundaryTight | StripeAlignment | WaleClosure)
