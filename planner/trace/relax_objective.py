"""The least-squares relaxation of ``planner.trace.relax`` (objective and conventions in its
module docstring): even-spacing rows, linearised wale-offset rows and anchor rows, solved and
re-linearised ``iterations`` times, each solution stepped back into the row limits.

Units: unknowns are the arcs s (n,) in P_w; positions handed to the wale term are divided by
P_w too, so every row of the system is in P_w.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from planner.knitgraph.graph import NONE, KnitGraph
from planner.trace.relax_layout import RowLayout, RowLimits, step_rows
from planner.trace.relax_params import RelaxParams
from planner.trace.relax_polylines import CoursePolylines
from planner.trace.tolerances import DIVISOR_FLOOR


@dataclass(frozen=True)
class LinearTerms:
    """Rows ``matrix @ s ≈ rhs`` of a least-squares system in the arcs s (P_w)."""

    matrix: sp.csr_matrix  # (m, n)
    rhs: np.ndarray  # (m,)


@dataclass(frozen=True)
class WaleEdges:
    """The wale edges u → v and the lateral offset each wants (P_w, along the row)."""

    ends: np.ndarray  # (m, 2) node ids (u, v)
    offsets: np.ndarray  # (m,) 0, or ±½ at an increase or a decrease


@dataclass(frozen=True)
class Relaxation:
    """One relaxation's arcs and the rows whose step was shortened on any iteration."""

    arcs: np.ndarray  # (n,) P_w, unwrapped
    limited: np.ndarray  # (R,) bool


def spacing_terms(layout: RowLayout) -> LinearTerms:
    """Rows s_b − s_a = g of every course edge (a, b): g = L / N on a closed row (its closing
    edge wraps, s_first + L − s_last), the stitch width 1 on an open row."""
    n = len(layout.s0)
    ri, ci, vals, rhs = [], [], [], []
    k = 0
    for r in layout.rows:
        m = len(r)
        lid = layout.line[r[0]]
        if m < 2:
            continue
        a, b = r[:-1], r[1:]
        if layout.closed[lid]:
            target = layout.length[lid] / m
            a, b = np.append(a, r[-1]), np.append(b, r[0])
            wrap = np.zeros(m)
            wrap[-1] = layout.length[lid]
        else:
            target = 1.0  # the stitch width P_w
            wrap = np.zeros(m - 1)
        e = len(a)
        ri += [np.arange(k, k + e)] * 2
        ci += [b, a]
        vals += [np.ones(e), -np.ones(e)]
        rhs.append(target - wrap)
        k += e
    if k == 0:
        return LinearTerms(sp.csr_matrix((0, n)), np.zeros(0))
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(ri), np.concatenate(ci))),
                      shape=(k, n))
    return LinearTerms(A, np.concatenate(rhs))


def wale_edges(g: KnitGraph) -> WaleEdges:
    """Every wale edge u → v with its target lateral offset: 0, except at an increase (u has
    two col_out: slot 0 sits half a stitch before u, slot 1 half after) and a decrease (v has
    two col_in: v sits half a stitch after its slot-0 parent, before its slot-1)."""
    we = g.wale_edges()
    if len(we) == 0:
        return WaleEdges(we, np.zeros(0))
    u, v = we[:, 0], we[:, 1]
    two_out = (g.col_out[u] != NONE).all(axis=1)
    two_in = (g.col_in[v] != NONE).all(axis=1)
    half = 0.5
    d = np.where(two_out, np.where(g.col_out[u, 0] == v, -half, half), 0.0)
    d += np.where(two_in, np.where(g.col_in[v, 0] == u, half, -half), 0.0)
    return WaleEdges(we, d)


def wale_terms(wales: WaleEdges, p: np.ndarray, tan: np.ndarray, s: np.ndarray
               ) -> LinearTerms:
    """Lateral offsets of the wale edges, linearised at positions ``p`` (n, 3; P_w) with unit
    row tangents ``tan`` (n, 3) and arcs ``s``, wanting ``wales.offsets``."""
    n = len(s)
    if len(wales.ends) == 0:
        return LinearTerms(sp.csr_matrix((0, n)), np.zeros(0))
    u, v = wales.ends[:, 0], wales.ends[:, 1]
    t = tan[u] + tan[v]
    t /= np.maximum(np.linalg.norm(t, axis=1), DIVISOR_FLOOR)[:, None]
    d = np.einsum("ij,ij->i", p[v] - p[u], t)
    cu, cv = np.einsum("ij,ij->i", tan[u], t), np.einsum("ij,ij->i", tan[v], t)
    m = len(u)
    A = sp.csr_matrix((np.concatenate([cv, -cu]), (np.tile(np.arange(m), 2),
                                                   np.concatenate([v, u]))), shape=(m, n))
    return LinearTerms(A, wales.offsets - d + cv * s[v] - cu * s[u])  # d + cv δv − cu δu = offset


def relax_once(curves: CoursePolylines, layout: RowLayout, limits: RowLimits,
               spacing: LinearTerms, wales: WaleEdges, params: RelaxParams,
               wale_weight: float) -> Relaxation:
    """One relaxation at ``wale_weight``: ``params.iterations`` least-squares solves, each
    re-linearising the wale term at the last iterate and stepped back into ``limits``."""
    P = float(params.period_w)
    s0 = layout.s0
    n = len(s0)
    s = s0.copy()
    limited = np.zeros(len(layout.rows), dtype=bool)
    cw, aw = params.course_weight, params.anchor_weight
    for _ in range(params.iterations):
        _, _, p, tan = curves.at(layout.line, layout.wrap(s) * P)
        wale = wale_terms(wales, p / P, tan, s)
        A = sp.vstack([cw * spacing.matrix, wale_weight * wale.matrix,
                       aw * sp.identity(n, format="csr")]).tocsr()
        b = np.concatenate([cw * spacing.rhs, wale_weight * wale.rhs, aw * s0])
        target = spsolve((A.T @ A).tocsc(), A.T @ b)  # SPD: the anchor rows give ≥ w² I
        step = step_rows(layout, limits, s, target)
        s = step.arcs
        limited |= step.limited
    return Relaxation(s, limited)
