"""Stripe texture of one closed-mod-P 1-form: integration along a spanning tree, exact integers.

Conventions (planner-math §3): for a 1-form σ with period P, integrate along a BFS spanning tree
from a root vertex with value 0 and store ``value[v] = α(v) mod P`` in [0, P). Every edge then
gets an integer **shift** ``shift[e] = round((value[i] + σ_e − value[j]) / P)`` (canonical
``e = (i, j)``), so that ``value[i] + σ_e = value[j] + P·shift[e]`` up to float error; the
residual is checked on every edge. Around face f the shifts sum to the stripe index
``k_f = (d1 σ)_f / P`` exactly (an integer by construction), which is also checked against d1.

Level sets ``α ≡ level (mod P)`` are handled with integers only: vertex v lies in the band
``level_index[v] = floor((value[v] − level) / P)``, a face lifts its corners by
``corner_lift[f, m]`` periods (0 for corner 0), and a level numbered n crosses an edge iff n lies
in the half-open range between the two (lifted) band indices of its ends. A vertex exactly on a
level counts as above it; ``choose_level`` nudges the level by at most 1 % of P so that no vertex
is within ``LEVEL_MARGIN · P`` of one (on meshes too dense for that, the widest gap, at least
``MIN_CLEARANCE · P``), so crossings never sit on vertices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from planner.dec import d1
from planner.errors import KnitStationError
from planner.forest import climb
from planner.mesh.record import Mesh
from planner.trace.tolerances import LEVEL_MARGIN, MIN_CLEARANCE, RESIDUAL_TOL


class TraceError(KnitStationError):
    """The forms cannot be traced (not closed mod P, or broken fields); names what and where."""


@dataclass
class StripeTexture:
    period: float
    level: float  # the traced level offset in [0, P)
    value: np.ndarray  # (V,) α mod P
    shift: np.ndarray  # (E,) int
    face_k: np.ndarray  # (F,) int stripe index
    corner_lift: np.ndarray  # (F, 4) int: lifts of corners 0, 1, 2 and of corner 0 again (= k)
    level_index: np.ndarray  # (V,) int band index of each vertex
    root: int


def integrate(mesh: Mesh, sigma: np.ndarray, period: float, nominal_level: float,
              root: int = 0, name: str = "form", tree: SpanningTree | None = None,
              d1_matrix: sp.csr_matrix | None = None) -> StripeTexture:
    """Integrate ``sigma`` from ``root`` and return its texture (raises ``TraceError``).
    ``tree``: ``spanning_tree(mesh, root)``, ``d1_matrix``: ``planner.dec.d1(mesh)`` when the
    caller has them already."""
    sigma = np.asarray(sigma, dtype=float)
    if sigma.shape != (mesh.n_edges,):
        raise TraceError(f"{name}: expected one value per edge ({mesh.n_edges}), got shape "
                         f"{sigma.shape}")
    if not np.all(np.isfinite(sigma)):
        bad = int(np.argmin(np.isfinite(sigma)))
        raise TraceError(f"{name}: has non-finite values (edge {bad})")
    if period <= 0:
        raise TraceError(f"{name}: period must be positive, got {period}")
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    nv = mesh.n_vertices
    alpha, reached = tree_values(mesh, sigma, root, tree)
    if reached != nv:
        raise TraceError(f"{name}: the mesh is not connected ({nv - reached} vertices are "
                         f"not reachable from vertex {root})")
    value = np.mod(alpha, period)
    value[value >= period] = 0.0
    raw = (value[i] + sigma - value[j]) / period
    shift = np.rint(raw).astype(np.int64)
    resid = np.abs(raw - shift)
    worst = int(np.argmax(resid))
    if resid[worst] > RESIDUAL_TOL:
        raise TraceError(
            f"{name}: not closed modulo P on edge {worst} ({int(i[worst])}-{int(j[worst])}): "
            f"integrating around a loop misses a whole period by {resid[worst]:.3g} P; a "
            "boundary or handle loop integral is not a multiple of P (missing constraint)")
    s = mesh.face_signs.astype(np.int64)
    step = s * shift[mesh.face_edges]  # lift gained along face edge m (corner m → m+1)
    lift = np.zeros((mesh.n_faces, 4), dtype=np.int64)
    lift[:, 1:] = np.cumsum(step, axis=1)
    face_k = lift[:, 3].copy()
    curl = (d1(mesh) if d1_matrix is None else d1_matrix) @ sigma / period
    bad = np.abs(curl - face_k)
    fw = int(np.argmax(bad)) if len(bad) else 0
    if len(bad) and bad[fw] > RESIDUAL_TOL:
        raise TraceError(f"{name}: d1σ/P on face {fw} is {curl[fw]:.6g}, not the integer "
                         f"{face_k[fw]} (the form is not closed modulo P there)")
    level = choose_level(value, period, nominal_level)
    level_index = np.floor((value - level) / period).astype(np.int64)
    return StripeTexture(period, level, value, shift, face_k, lift, level_index, int(root))


@dataclass(frozen=True)
class SpanningTree:
    """The BFS spanning tree ``tree_values`` integrates along: it depends on the mesh and the
    root only, so a caller integrating many forms on one mesh makes it once."""

    root: int
    child: np.ndarray  # (r − 1,) vertices reached after the root, in BFS order
    parent: np.ndarray  # (r − 1,) the tree parent of each
    edge: np.ndarray  # (r − 1,) canonical edge id between them
    sign: np.ndarray  # (r − 1,) +1.0 where the edge runs parent → child (parent < child)
    levels: np.ndarray  # (d + 1,) offsets into ``child`` of each BFS depth 1..d (contiguous)

    @property
    def reached(self) -> int:
        """Number of vertices reached (the root's component)."""
        return len(self.child) + 1


def spanning_tree(mesh: Mesh, root: int = 0) -> SpanningTree:
    """The BFS spanning tree of the mesh's edges from ``root``."""
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    nv = mesh.n_vertices
    adj = sp.csr_matrix((np.arange(1, mesh.n_edges + 1, dtype=float), (i, j)), shape=(nv, nv))
    adj = adj + adj.T
    order, pred = breadth_first_order(adj, root, directed=False, return_predecessors=True)
    # scipy returns int32 ids: widen before the edge-key products (they overflow past ~46k V)
    child = order[1:].astype(np.int64)
    parent = pred[child].astype(np.int64)
    keys = mesh.edges[:, 0] * (nv + 1) + mesh.edges[:, 1]
    tree_e = np.searchsorted(keys, np.minimum(parent, child) * (nv + 1)
                             + np.maximum(parent, child))
    # depth of every vertex: steps to the root, by pointer doubling along the parents
    up = np.arange(nv, dtype=np.int64)
    up[child] = parent
    _, depth = climb(up, np.ones(nv, dtype=np.int64))
    d = depth[child]  # non-decreasing: BFS order
    levels = np.searchsorted(d, np.arange(1, int(d[-1]) + 2 if len(d) else 1))
    return SpanningTree(int(root), child, parent, tree_e, np.where(parent < child, 1.0, -1.0),
                        levels)


def tree_values(mesh: Mesh, sigma: np.ndarray, root: int = 0,
                tree: SpanningTree | None = None) -> tuple[np.ndarray, int]:
    """(∫σ from ``root`` along a BFS spanning tree at every vertex (V,), number of vertices
    reached); a vertex not reached (another component) keeps 0. ``tree``: the
    ``spanning_tree(mesh, root)`` when the caller has it already."""
    if tree is None:
        tree = spanning_tree(mesh, root)
    elif tree.root != root:
        raise TraceError(f"the spanning tree was made from vertex {tree.root}, not {root}")
    step = tree.sign * np.asarray(sigma, dtype=float)[tree.edge]
    alpha = np.zeros(mesh.n_vertices)
    # one BFS depth at a time: every parent is set before its children (the same one sum per
    # vertex as a walk in BFS order)
    for a, b in zip(tree.levels[:-1].tolist(), tree.levels[1:].tolist(), strict=True):
        alpha[tree.child[a:b]] = alpha[tree.parent[a:b]] + step[a:b]
    return alpha, tree.reached


def choose_level(value: np.ndarray, period: float, nominal: float) -> float:
    """A level within 1 % of P from ``nominal`` that stays clear of every vertex value.

    Prefers the clearance ``LEVEL_MARGIN · P`` at the level nearest ``nominal``; on dense meshes,
    where vertex values are closer together than that, it takes the middle of the widest gap
    between vertex values in the window (clearance ≥ ``MIN_CLEARANCE · P``, far above rounding).
    """
    window = 0.01
    frac = np.mod((np.asarray(value) - nominal) / period + 0.5, 1.0) - 0.5  # in [-0.5, 0.5)
    near = np.sort(frac[np.abs(frac) <= window + LEVEL_MARGIN])
    pts = np.concatenate([[-window - LEVEL_MARGIN], near, [window + LEVEL_MARGIN]])
    lo, hi = pts[:-1], pts[1:]
    half = 0.5 * (hi - lo)
    mid = 0.5 * (hi + lo)
    # the offset nearest 0 inside each gap that keeps LEVEL_MARGIN from both sides
    a, b = lo + LEVEL_MARGIN, hi - LEVEL_MARGIN
    ok = (a <= b) & (b >= -window) & (a <= window)
    if ok.any():
        offs = np.clip(0.0, np.maximum(a[ok], -window), np.minimum(b[ok], window))
        best = float(offs[np.argmin(np.abs(offs))])
        return float(np.mod(nominal + best * period, period))
    inside = (mid >= -window) & (mid <= window)
    if inside.any() and half[inside].max() >= MIN_CLEARANCE:
        k = np.flatnonzero(inside)[np.argmax(half[inside])]
        return float(np.mod(nominal + mid[k] * period, period))
    raise TraceError("cannot find a level offset that avoids every vertex: vertex values are "
                     f"closer than {MIN_CLEARANCE:g} P everywhere within 1 % of P of the "
                     "nominal level (a degenerate form)")


def lifted_values(tex: StripeTexture, mesh: Mesh) -> np.ndarray:
    """(F, 4) lifted corner values A_0, A_1, A_2, A_3 = A_0 + P k_f of every face."""
    v = tex.value[np.concatenate([mesh.faces, mesh.faces[:, :1]], axis=1)]
    return v + tex.period * tex.corner_lift


def lifted_bands(tex: StripeTexture, mesh: Mesh) -> np.ndarray:
    """(F, 4) lifted band indices of corners 0, 1, 2, 0 (the last one + k_f)."""
    corners = np.concatenate([mesh.faces, mesh.faces[:, :1]], axis=1)
    return tex.level_index[corners] + tex.corner_lift
