"""Automatic S1 pairing (paper §4.1, "future work" there): singular triangles → pairs → S1.

1. **Singular triangles** come from S2 (``plan_s2``, helix-free when it converged) or from the
   Knöppel start alone (``source="knoppel"``, faster, may pair offset triangles).
2. **Reeb graph of h** (discrete): faces are cut into ``bands`` equal slices of their mean time
   (fewer where the mesh is coarse: a slice is at least twice a face's extent in h);
   a node is a face-connected component of one slice, an arc joins components of neighbouring
   slices that share an edge, weighted by the slice height. The Reeb distance of two faces is
   the shortest path between their nodes, plus ``|h_a − h_b|`` inside one node; 3-D distance
   (scaled by ``tolerances.REEB_TIE`` / mesh size) breaks ties.
3. **Pairing**: +1 faces are matched to −1 faces by minimum total Reeb distance
   (``scipy.optimize.linear_sum_assignment``); a face with |k| > 1 enters |k| times.
4. **Constraints**: each face keeps its index (``FaceIndex``) and each pair gets a level-set
   constraint ``∫σ_c = 0`` along a shortest edge path between a corner of each face (the path
   touches the two faces only at corners, so it avoids the singular interiors); faces that
   share a corner are already joined and get none. The wale
   indices are kept as found. Then ``planner.solve.solve_s1`` solves exactly.
5. **Values from S2** (``source="s2"``): each pair's level set takes the value ∫γσ that S2's
   helix-free course form has along γ, not 0: with 0, S1's energy minimum may wind a course
   round a tube between two pairs (the sock with ``--end-tips``: one helix; the bunny: two),
   while S2's form, which satisfies the same face indices, is then a feasible point that has
   none.
6. **Helix joins**: a helix left after the solve names the faces where its stripe is born and
   dies; those two are joined by a further level set (value 0) and S1 solves again, at most
   ``HELIX_ROUNDS`` times (``AutoPairResult.helix_joins``; the plan's report lists them).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import connected_components, dijkstra

from planner.constraints import ConstraintSet, FaceIndex, LevelSet, VertexPath
from planner.knitgraph.check import CheckReport, check_knitgraph
from planner.mesh.record import Mesh
from planner.progress import Progress, no_progress
from planner.s2.cycles import face_time
from planner.s2.knoppel import phase_course, phase_wale, stripe_form
from planner.s2.strategy import S2Error, plan_s2
from planner.s2.tolerances import REEB_TIE, TINY
from planner.solve import S1Solution, solve_s1
from planner.trace import TraceResult, trace_knitgraph


@dataclass
class AutoPairResult:
    pairs: list[tuple[int, int]]  # (+1 face, −1 face) course pairs
    reeb_distance: list[float]  # per pair
    constraints: ConstraintSet  # what S1 solved
    solution: S1Solution
    trace: TraceResult
    check: CheckReport
    source: str
    seconds: float
    helix_joins: list[tuple[int, int]] = field(default_factory=list)  # (birth, death) faces
    source_helices: int = 0  # helices the S2 solve that supplied the faces left (s2 source)


HELIX_ROUNDS = 4  # S1 re-solves that join the two ends of each helical stripe left


def reeb_distances(mesh: Mesh, time: np.ndarray, faces_a: np.ndarray, faces_b: np.ndarray,
                   bands: int = 64) -> np.ndarray:
    """(len(a), len(b)) Reeb-graph distances of faces (module docstring, step 2)."""
    hf = face_time(mesh, time)
    lo, hi = float(hf.min()), float(hf.max())
    # slices at least twice a face's own extent in h, so the faces of one level stay connected
    extent = float(np.median(np.ptp(np.asarray(time, dtype=float)[mesh.faces], axis=1)))
    width = max((hi - lo) / bands, 2.0 * extent, TINY)
    bands = max(1, int(np.ceil((hi - lo) / width)))
    band = np.minimum(((hf - lo) / width).astype(np.int64), bands - 1)
    ef = mesh.edge_faces
    inner = (ef >= 0).all(axis=1)
    f0, f1 = ef[inner, 0], ef[inner, 1]
    same = band[f0] == band[f1]
    n = mesh.n_faces
    adj = sp.csr_matrix((np.ones(int(same.sum())), (f0[same], f1[same])), shape=(n, n))
    ncomp, comp = connected_components(adj, directed=False)
    pairs = np.unique(np.sort(np.column_stack([comp[f0[~same]], comp[f1[~same]]]), axis=1),
                      axis=0)  # one arc per pair of components (duplicates would add up)
    arcs = sp.csr_matrix((np.full(len(pairs), width), (pairs[:, 0], pairs[:, 1])),
                         shape=(ncomp, ncomp))
    src = np.unique(comp[faces_a])
    dist = dijkstra(arcs, directed=False, indices=src)
    row = {int(c): r for r, c in enumerate(src)}
    d = np.array([[dist[row[int(comp[a])], comp[b]] for b in faces_b] for a in faces_a])
    d = d + np.abs(hf[faces_a][:, None] - hf[faces_b][None, :]) * (d == 0)
    centre = mesh.vertices[mesh.faces].mean(axis=1)
    size = float(np.ptp(mesh.vertices, axis=0).max()) or 1.0
    d3 = np.linalg.norm(centre[faces_a][:, None] - centre[faces_b][None, :], axis=2)
    return d + REEB_TIE * (hi - lo) * d3 / size


def pair_singular_faces(mesh: Mesh, time: np.ndarray, k_faces: np.ndarray
                        ) -> tuple[list[tuple[int, int]], list[float]]:
    """Match every +1 to a −1 face by minimum total Reeb distance."""
    k = np.asarray(k_faces, dtype=np.int64)
    plus = np.repeat(np.nonzero(k > 0)[0], k[k > 0])
    minus = np.repeat(np.nonzero(k < 0)[0], -k[k < 0])
    if len(plus) != len(minus):
        raise S2Error(f"the course indices sum to {int(k.sum()):+d}, not 0: they cannot all be "
                      "paired (boundary alignment needs a zero sum)")
    if not len(plus):
        return [], []
    d = reeb_distances(mesh, time, plus, minus)
    r, c = linear_sum_assignment(d)
    return ([(int(plus[i]), int(minus[j])) for i, j in zip(r, c, strict=True)],
            [float(d[i, j]) for i, j in zip(r, c, strict=True)])


def _corner_path(mesh: Mesh, a: int, b: int) -> tuple[int, ...]:
    """The closest pair of corners of faces a and b (the constraint joins them)."""
    va, vb = mesh.faces[a], mesh.faces[b]
    d = np.linalg.norm(mesh.vertices[va][:, None] - mesh.vertices[vb][None, :], axis=2)
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    return (int(va[i]), int(vb[j]))


def auto_pair_s1(mesh: Mesh, omega_c: np.ndarray, omega_w: np.ndarray,
                 constraints: ConstraintSet | None, period_c: float, period_w: float, *,
                 time: np.ndarray, source: str = "s2", progress: Progress = no_progress
                 ) -> AutoPairResult:
    """Pair singular triangles automatically and solve S1 with them (module docstring)."""
    if source not in ("s2", "knoppel"):
        raise S2Error(f"unknown source {source!r} of singular triangles (use s2 or knoppel)")
    t0 = _time.perf_counter()
    cset = constraints or ConstraintSet()
    source_helices = 0
    if source == "s2":
        s2 = plan_s2(mesh, omega_c, omega_w, cset, period_c, period_w, time=time,
                     progress=progress)
        kc, kw = s2.k_c, s2.k_w
        source_helices = s2.helices_after
    else:
        _, kc = stripe_form(mesh, omega_c, phase_course(mesh, omega_c, period_c,
                                                        cset.root_loop), period_c)
        _, kw = stripe_form(mesh, omega_w, phase_wale(mesh, omega_w, period_w), period_w)
    progress("autopair", 0.0, f"pairing {int(np.abs(kc).sum())} course singular faces")
    pairs, dist = pair_singular_faces(mesh, time, kc)
    given = {(c.face, c.form) for c in cset.entries if isinstance(c, FaceIndex)}
    entries = list(cset.entries)
    for form, k in (("course", kc), ("wale", kw)):
        for f in np.nonzero(k)[0]:
            if (int(f), form) not in given:
                entries.append(FaceIndex(int(f), int(k[f]), form, f"autopair {form} face {f}"))
    for n, (a, b) in enumerate(pairs):
        path = _corner_path(mesh, a, b)
        if path[0] != path[1]:
            entries.append(LevelSet(VertexPath(path), 0.0, "course",
                                    f"autopair level set {n} (faces {a}, {b})"))
    if source == "s2":  # the level sets keep the values S2's helix-free form has on them
        entries = _s2_values(mesh, cset, entries, s2.sigma_c, period_c)
    joined = {frozenset(p) for p in pairs}
    joins: list[tuple[int, int]] = []
    for rnd in range(HELIX_ROUNDS + 1):
        cs = replace(cset, entries=tuple(entries))
        progress("autopair", 0.3 + 0.6 * rnd / (HELIX_ROUNDS + 1),
                 f"S1 with {len(pairs)} pairs and {len(joins)} helix joins")
        sol = solve_s1(mesh, omega_c, omega_w, cs, period_c, period_w, progress=progress)
        tr = trace_knitgraph(mesh, sol.course.sigma, sol.wale.sigma, period_c, period_w,
                             time=time, progress=progress)
        rep = check_knitgraph(tr.graph, tr.row_ends)
        new = _helix_joins(rep, joined) if rnd < HELIX_ROUNDS else []
        if not new:
            break
        for a, b in new:
            joined.add(frozenset((a, b)))
            joins.append((a, b))
            path = _corner_path(mesh, a, b)
            if path[0] != path[1]:
                entries.append(LevelSet(VertexPath(path), 0.0, "course",
                                        f"autopair helix join {len(joins)} (faces {a}, {b})"))
    return AutoPairResult(pairs, dist, cs, sol, tr, rep, source, _time.perf_counter() - t0,
                          joins, source_helices)


def _s2_values(mesh: Mesh, cset: ConstraintSet, entries: list, sigma: np.ndarray,
               period: float) -> list:
    """The pair level sets with value ∫γσ of S2's course form instead of 0."""
    from planner.constraints import compile_system

    system = compile_system(mesh, replace(cset, entries=tuple(entries)), "course", period)
    value = {}
    for r, lab in enumerate(system.row_labels):
        if lab.startswith("autopair level set"):
            value[lab.split(":")[0]] = float((system.A[r] @ sigma).ravel()[0])
    out = []
    for c in entries:
        if isinstance(c, LevelSet) and c.label in value:
            c = replace(c, value=value[c.label])
        out.append(c)
    return out


def _helix_joins(rep: CheckReport, joined: set[frozenset[int]]) -> list[tuple[int, int]]:
    """(birth face, death face) of every helical stripe whose two ends are not joined yet."""
    out = []
    for h in rep.helices:
        for a in h.birth_faces[:1]:
            for b in h.death_faces[:1]:
                if a != b and frozenset((a, b)) not in joined:
                    out.append((a, b))
    return list(dict.fromkeys(out))
