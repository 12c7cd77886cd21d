"""Time functions ``h``: where the knit starts (0) and where it ends (1 at the farthest end).

Two kinds (``TIME_FUNCTIONS``; ``time_function`` picks one): ``harmonic_time`` (the paper's)
and ``distance_time`` (a smoothed geodesic distance from the start, below).

Conventions (paper §3.1, planner-math §1):

* ``h`` is piecewise linear, one value per vertex, and discrete harmonic for the cotan Laplacian
  ``L = d0ᵀ diag(w) d0`` (raw weights, ``planner.dec.laplacian``) at every vertex that is not
  fixed: ``L_II h_I = −L_IB h_B``.
* Fixed (Dirichlet) vertices: ``h = 0`` on every vertex of the start loops; on every vertex of
  end loop e, ``h = d_e / max d`` (``balance_ends``, the default) or 1, where ``d_e`` is the mean
  over e's vertices of the shortest edge-path length from the start loops; with one end loop
  that is 1. ``h = 1`` at one or more end vertices (a cap, e.g. the pole of a hat; the tips of
  a glove's fingers, ``planner.ends``).
* Why the end loops are balanced: rows follow the unit gradient of h, so the course form
  wants rows ``P_c`` apart everywhere, but a level set of h lies at the same arc distance from
  the start only where ``|∇h|`` is the same along it. With h = 1 on every end, a short branch
  gets a steep h and a long one a shallow h (the sweater: the neck 160 mm, the cuffs ~520 mm
  above the armpits), so the level sets through the junction bend and the rows spread there
  unless S2 keeps short rows. With end values in proportion to the ends' distances every
  branch climbs at about the same rate. Measured (sweater, 16 mm): wale edges within 10 %
  83.7 → 87.7 %. End vertices stay at 1: a point value hardly sets the gradient of its branch
  (the harmonic function has a log singularity there), and scaling the bunny's tips lowered
  its wale share 86 → 82 %.
* Safeguard: if a balanced end loop is not above its neighbours (``h`` at some vertex next to
  the loop ≥ its value: a short branch next to a junction that is already higher, so
  knitting would run backwards into it), every end loop gets 1 instead.
* Every other boundary loop is free: the natural (Neumann) condition of ``L`` applies there.
* With obtuse triangles ``L`` has negative off-diagonal weights and the discrete maximum principle
  can fail slightly, so ``h`` may leave [0, 1] by a small amount; it is not clipped.

``distance_time`` (why: rows follow the unit gradient of h and are ``P_c`` apart only where
a level set of h lies at one arc distance from the start; a harmonic h is steep in short
branches and flat in long ones or round a bend, so its rows spread unless S2 keeps short
rows, which its helix elimination mostly cancels; a distance's level sets are ``P_c`` apart
by construction):

* Heat method (Crane, Weischedel, Wardetzky 2013): ``(M + t L) u = δ`` with M the lumped
  vertex areas (a third of each adjacent face), L as above, δ = 1 on the start loop
  vertices and ``t`` = (mean edge length)², or ``D² / (4 HEAT_DECAY)`` if larger (D the
  longest edge path from the start): u decays like ``exp(−d²/4t)`` and must not underflow to
  0 before the far end, where it would give no direction (the bunny, ~60 edges long, lost its
  head's directions at t = h²). ``X_f = −∇u_f / |∇u_f|`` per face (faces with ∇u = 0 left
  out).
* ``φ`` minimises ``Σ_e w_e ((d0 φ)_e − x_e)²`` (clamped cotan weights
  ``planner.dec.energy_weights``, ``x`` the edge form of X as in ``planner.guidance``) with
  φ = 0 on the start loops: a geodesic distance in mesh units. Solved once with the ends free,
  which gives each end's distance ``d_e`` (the mean of φ over its vertices), and, with end
  loops, again with φ = ``d_e`` fixed on each (rows parallel to the loop, as the boundary
  alignment wants); an end vertex keeps its free value, which is its d_e.
* ``h = φ / max d_e``: 0 on the start, 1 at the farthest end, the others at their distance.
* Fallback: if a vertex next to an end lies more than ``FLANK`` median edge lengths above
  the end's value, or any vertex that much above the farthest end, an end is on a flank of
  the distance or part of the mesh lies beyond every end (not where the knit closes), so the
  harmonic h (whose maxima are the ends) is returned instead. Less than that is allowed: the
  smoothed distance peaks up to half an edge off a tip vertex (bunny, sock), and on a
  rounded tip it can have a few more maxima within a few edges of it, which the tracer
  closes like the tip (measured: no helices or dead ends on the shared and bundled models).
* Measured (S2 at the benchmark periods, ``benchmarks.evenness --time``): wale edges within
  10 % rise on the bunny, the sweater, the mitten, the glove and the sock at half period;
  they fall on the cactus and on the sock at F = 1 (more decreases: geodesic wales converge
  where the fronts meet, and a decrease's diagonal edges are √(1 + ¼) P long at ideal
  spacing). So neither kind wins everywhere: ``plan`` defaults to ``auto``
  (``planner.params.DEFAULT_TIME``; decided in ``planner.pipeline``), the harmonic plan and,
  where its stitches are uneven, the distance plan too, keeping the more even.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import dijkstra

from planner.dec import d0, energy_weights, face_normals, laplacian
from planner.errors import InputError
from planner.guidance import edge_form, face_gradients
from planner.mesh.record import Mesh
from planner.params import TIME_FUNCTIONS
from planner.tolerances import DIVISOR_FLOOR

HEAT_DECAY = 300.0  # heat method: u may fall to exp(−HEAT_DECAY) at the farthest vertex
FLANK = 0.75  # median edges an end's neighbour may rise above it (distance_time)


class TimeFunctionError(InputError):
    """The start/end choice cannot define a time function on this mesh."""


def _check_loops(mesh: Mesh, ids: Sequence[int], what: str) -> list[int]:
    n = len(mesh.loops)
    out = []
    for i in ids:
        if not isinstance(i, int | np.integer) or not 0 <= int(i) < n:
            have = f"loop ids 0..{n - 1}" if n else "no boundary loops"
            raise TimeFunctionError(f"{what} loop {i!r} does not exist: the mesh has {have} "
                                    "(list them with `knit-station mesh MESH`)")
        if int(i) in out:
            raise TimeFunctionError(f"{what} loop {int(i)} is given twice")
        out.append(int(i))
    return out


def harmonic_time(mesh: Mesh, start_loops: Sequence[int], end_loops: Sequence[int] = (),
                  end_vertex: int | Sequence[int] | None = None, *,
                  balance_ends: bool = True) -> np.ndarray:
    """Harmonic ``h`` (V,) with 0 on ``start_loops`` and, on ``end_loops``, 1 or (with
    ``balance_ends`` and several end loops) each loop's distance from the start over the
    largest (module docstring), or 1 at ``end_vertex`` (one vertex id or several).

    Raises ``TimeFunctionError`` for unknown loop ids, a loop used as start and end, no start, no
    end, both an end loop and an end vertex, an end vertex out of range, given twice or on a
    start loop.
    """
    start, end, h_fixed = _fixed_values(mesh, start_loops, end_loops, end_vertex)
    if len(end) > 1 and balance_ends:
        values = end_loop_values(mesh, start, end)
        balanced = h_fixed.copy()
        for i, v in zip(end, values, strict=True):
            balanced[mesh.loops[i].vertices] = v
        h = _dirichlet_solve(mesh, balanced)
        if _ends_on_top(mesh, h, [mesh.loops[i].vertices for i in end], values):
            return h
    for i in end:
        h_fixed[mesh.loops[i].vertices] = 1.0
    return _dirichlet_solve(mesh, h_fixed)


def _fixed_values(mesh: Mesh, start_loops: Sequence[int], end_loops: Sequence[int],
                  end_vertex: int | Sequence[int] | None
                  ) -> tuple[list[int], list[int], np.ndarray]:
    """(start loops, end loops, values: 0 on the start loops, 1 at the end vertices, NaN
    elsewhere), after checking the choice (the errors ``harmonic_time`` lists)."""
    start = _check_loops(mesh, start_loops, "start")
    end = _check_loops(mesh, end_loops, "end")
    if not start:
        raise TimeFunctionError("no start loop given: choose the boundary loop where knitting "
                                "begins (--start LOOP)")
    both = sorted(set(start) & set(end))
    if both:
        raise TimeFunctionError(f"loop {both[0]} is both a start and an end loop: h cannot be 0 "
                                "and 1 on the same loop; choose different loops")
    if isinstance(end_vertex, Sequence) and not isinstance(end_vertex, str):
        vertices = list(end_vertex)
        if not vertices:
            end_vertex = None
    else:
        vertices = [] if end_vertex is None else [end_vertex]
    if end and end_vertex is not None:
        raise TimeFunctionError("give either end loops or an end vertex, not both")
    if not end and end_vertex is None:
        raise TimeFunctionError("no end given: choose end loops (--end LOOP) or, for a mesh with "
                                "one opening, the vertex or vertices where knitting ends "
                                "(--end-vertex V[,V...], or --end-tips to find them)")
    h_fixed = np.full(mesh.n_vertices, np.nan)
    for i in start:
        h_fixed[mesh.loops[i].vertices] = 0.0
    for v in vertices:
        if not isinstance(v, int | np.integer) or not 0 <= int(v) < mesh.n_vertices:
            raise TimeFunctionError(f"end vertex {v!r} does not exist: vertex ids are "
                                    f"0..{mesh.n_vertices - 1}")
        if h_fixed[int(v)] == 0.0:
            raise TimeFunctionError(f"end vertex {int(v)} lies on a start loop; choose a vertex "
                                    "away from where knitting begins")
        if h_fixed[int(v)] == 1.0:
            raise TimeFunctionError(f"end vertex {int(v)} is given twice")
        h_fixed[int(v)] = 1.0
    return start, end, h_fixed


def distance_time(mesh: Mesh, start_loops: Sequence[int], end_loops: Sequence[int] = (),
                  end_vertex: int | Sequence[int] | None = None) -> np.ndarray:
    """Smoothed geodesic distance from ``start_loops`` (V,), 0 there and 1 at the farthest of
    ``end_loops`` or ``end_vertex`` (module docstring; the harmonic h where an end is not a
    local maximum). Raises ``TimeFunctionError`` as ``harmonic_time`` does."""
    start, end, h_fixed = _fixed_values(mesh, start_loops, end_loops, end_vertex)
    ends = [np.asarray(mesh.loops[i].vertices) for i in end] + \
        [np.array([v]) for v in np.nonzero(h_fixed == 1.0)[0]]
    src = np.concatenate([mesh.loops[i].vertices for i in start])
    x = _unit_distance_form(mesh, src)
    fixed = np.full(mesh.n_vertices, np.nan)
    fixed[src] = 0.0
    phi = _fit_potential(mesh, x, fixed)
    d = np.array([float(phi[e].mean()) for e in ends])
    if not (np.isfinite(d).all() and (d > 0).all()):
        return harmonic_time(mesh, start_loops, end_loops, end_vertex)
    if end:  # end loops hold one value each (rows parallel to them); end vertices stay free
        for e, v in zip(ends, d, strict=True):
            fixed[e] = v
        phi = _fit_potential(mesh, x, fixed)
    length = np.linalg.norm(mesh.vertices[mesh.edges[:, 1]] - mesh.vertices[mesh.edges[:, 0]],
                            axis=1)
    rise = FLANK * float(np.median(length))
    if phi.max() > d.max() + rise or not _ends_on_top(mesh, phi, ends, d + rise):
        return harmonic_time(mesh, start_loops, end_loops, end_vertex)
    return phi / d.max()


def time_function(mesh: Mesh, start_loops: Sequence[int], end_loops: Sequence[int] = (),
                  end_vertex: int | Sequence[int] | None = None, kind: str = "harmonic"
                  ) -> np.ndarray:
    """``harmonic_time`` or ``distance_time`` by ``kind`` (one of ``TIME_FUNCTIONS``)."""
    if kind == "harmonic":
        return harmonic_time(mesh, start_loops, end_loops, end_vertex)
    if kind == "distance":
        return distance_time(mesh, start_loops, end_loops, end_vertex)
    if kind == "auto":  # a choice between two plans, made where both can be traced
        raise TimeFunctionError("time function 'auto' is chosen by planner.pipeline.plan_mesh "
                                "(it plans harmonic, then distance where needed); give "
                                "'harmonic' or 'distance' here")
    raise TimeFunctionError(f"unknown time function {kind!r}: use "
                            f"{' or '.join(TIME_FUNCTIONS)}")


def _path_distance(mesh: Mesh, src: np.ndarray) -> np.ndarray:
    """Shortest edge-path length (V,) from any vertex of ``src`` (inf where unreachable)."""
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    length = np.linalg.norm(mesh.vertices[j] - mesh.vertices[i], axis=1)
    n = mesh.n_vertices
    graph = sp.coo_matrix((np.r_[length, length], (np.r_[i, j], np.r_[j, i])),
                          shape=(n, n)).tocsr()
    return dijkstra(graph, indices=src, min_only=True)


def _unit_distance_form(mesh: Mesh, src: np.ndarray) -> np.ndarray:
    """Edge form (E,) of the heat method's unit field X pointing away from ``src``."""
    _, area = face_normals(mesh)
    mass = np.bincount(mesh.faces.ravel(), np.repeat(area / 3.0, 3), minlength=mesh.n_vertices)
    length = np.linalg.norm(mesh.vertices[mesh.edges[:, 1]] - mesh.vertices[mesh.edges[:, 0]],
                            axis=1)
    far = _path_distance(mesh, src)
    far = float(far[np.isfinite(far)].max(initial=0.0))
    # t = h² (Crane et al.), larger where exp(−d²/4t) would underflow before the far end
    t = max(float(np.mean(length)) ** 2 if len(length) else 1.0, far ** 2 / (4.0 * HEAT_DECAY))
    delta = np.zeros(mesh.n_vertices)
    delta[src] = 1.0
    u = spla.splu((sp.diags(mass) + t * laplacian(mesh)).tocsc()).solve(delta)
    grad = face_gradients(mesh, u)
    norm = np.linalg.norm(grad, axis=1)
    valid = norm > 0.0  # u decays like exp(−d²/4t): tiny gradients far away still point right
    field = -grad / np.maximum(norm, DIVISOR_FLOOR)[:, None]
    return edge_form(mesh, field, valid)


def _fit_potential(mesh: Mesh, x: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """φ minimising ``Σ_e w_e ((d0 φ)_e − x_e)²`` with φ = ``fixed`` where that is not NaN."""
    D = d0(mesh)
    W = sp.diags(energy_weights(mesh))
    A = (D.T @ W @ D).tocsr()
    b = D.T @ (W @ x)
    known = ~np.isnan(fixed)
    free, fx = np.nonzero(~known)[0], np.nonzero(known)[0]
    phi = np.where(known, fixed, 0.0)
    if len(free):
        rhs = b[free] - A[free][:, fx] @ phi[fx]
        phi[free] = spla.splu(A[free][:, free].tocsc()).solve(rhs)
    return phi


def end_loop_values(mesh: Mesh, start_loops: Sequence[int], end_loops: Sequence[int]
                    ) -> np.ndarray:
    """``d_e / max d`` per end loop (module docstring): ``d_e`` the mean over the loop's
    vertices of the shortest edge-path length from any start loop vertex. All 1 where some
    end is not reachable from the start (a mesh in pieces: nothing to balance)."""
    dist = _path_distance(mesh, np.concatenate([mesh.loops[s].vertices for s in start_loops]))
    d = np.array([float(dist[mesh.loops[e].vertices].mean()) for e in end_loops])
    if not np.isfinite(d).all() or d.max() <= 0:
        return np.ones(len(end_loops))
    return d / d.max()


def _ring(mesh: Mesh, vertices: np.ndarray) -> np.ndarray:
    """The vertices next to ``vertices`` (sharing an edge), not among them."""
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    on = np.zeros(mesh.n_vertices, dtype=bool)
    on[vertices] = True
    return np.r_[j[on[i] & ~on[j]], i[on[j] & ~on[i]]]


def _ends_on_top(mesh: Mesh, h: np.ndarray, ends: Sequence[np.ndarray],
                 values: np.ndarray) -> bool:
    """Whether every vertex next to an end (its vertices, not on it) lies below its value."""
    for e, v in zip(ends, values, strict=True):
        nbr = _ring(mesh, e)
        if len(nbr) and h[nbr].max() >= v:
            return False
    return True


def _dirichlet_solve(mesh: Mesh, h_fixed: np.ndarray) -> np.ndarray:
    """Solve ``L_II h_I = −L_IB h_B`` where ``h_fixed`` is NaN on the free vertices."""
    L = laplacian(mesh).tocsr()
    fixed = ~np.isnan(h_fixed)
    free = np.nonzero(~fixed)[0]
    h = np.where(fixed, h_fixed, 0.0)
    if len(free):
        L_ii = L[free][:, free].tocsc()
        rhs = -(L[free][:, np.nonzero(fixed)[0]] @ h[fixed])
        h[free] = spla.splu(L_ii).solve(rhs)
    return h
