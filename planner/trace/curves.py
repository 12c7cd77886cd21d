"""Level curves of one stripe texture, face by face (planner-math §3 and §5 steps 1–3).

* **Edge crossings** are computed once per canonical edge, so both faces of an edge see the same
  points: level n (in the frame of the edge's first vertex) crosses edge (i, j) at
  ``t = (level + nP − value[i]) / (value[j] + P·shift − value[i])`` (t measured from i).
* **Regular faces** (k_f = 0): the crossings of one face-local level lie on exactly two edges and
  are joined by a straight segment.
* **Singular faces** use Knöppel's interpolant, written in polar form about the barycentre c:
  ``α = lin(c) + P k ψ + ρ D(ψ)`` (ψ the lifted ray angle in units of a full turn, ρ ∈ [0, 1] the
  fraction of the way to the boundary, D piecewise linear). The boundary crossings are the edge
  crossings above, at ψ = q + s/3 for the lifted level n + k q (s ∈ [0, 3) the boundary
  parameter); the centre is reached by the lifted level whose ``ψ0 = (L − lin(c))/(P k)``. Each
  curve is the stretch between consecutive ends (in ψ, same lifted level) where 0 ≤ ρ ≤ 1; it is
  sampled as a polyline (``SAMPLES_PER_TURN``) with exact end points. Exactly |k| curves of each
  level class end at the centre; there a course row ends (short-row end) or a wale ends
  (increase/decrease).

A ``Piece`` is one curve inside one face with ends that are crossing ids (≥ 0) or ``CENTRE``.
Points are barycentric coordinates of the face.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.texture import StripeTexture, TraceError, lifted_bands, lifted_values

CENTRE = -1
SAMPLES_PER_TURN = 48


class CrossingIndex(Mapping):
    """(edge, level) → crossing id, computed from the per-edge ranges (ids run by edge, then
    level), so nothing is stored per crossing."""

    def __init__(self, start: np.ndarray, first: np.ndarray, count: np.ndarray):
        self._start, self._first, self._count = start, first, count

    def __getitem__(self, key: tuple[int, int]) -> int:
        e, n = key
        if not (0 <= e < len(self._start)) or not (0 <= n - self._first[e] < self._count[e]):
            raise KeyError(key)
        return int(self._start[e] + n - self._first[e])

    def __iter__(self) -> Iterator[tuple[int, int]]:
        for e, (f, c) in enumerate(zip(self._first.tolist(), self._count.tolist(),
                                       strict=True)):
            for n in range(f, f + c):
                yield e, n

    def __len__(self) -> int:
        return int(self._count.sum())


@dataclass
class Crossings:
    edge: np.ndarray  # (X,) edge id
    level: np.ndarray  # (X,) level number in the frame of the edge's first vertex
    t: np.ndarray  # (X,) position from edges[e, 0]
    lookup: Mapping[tuple[int, int], int]  # (edge, level) → crossing id
    start: np.ndarray  # (E,) id of each edge's first crossing (ids run by edge, then level)
    first: np.ndarray  # (E,) level of each edge's first crossing


@dataclass
class Piece:
    face: int
    ends: tuple[int, int]  # crossing ids or CENTRE
    bary: np.ndarray  # (K, 3) barycentric points from ends[0] to ends[1]


@dataclass
class PieceArrays:
    """The pieces of one texture as flat arrays, in the order of ``face_pieces`` (the tracer's
    working form): piece p has ``bary[start[p]:start[p + 1]]``."""

    face: np.ndarray  # (p,) int
    ends: np.ndarray  # (p, 2) int: crossing ids or CENTRE
    start: np.ndarray  # (p + 1,) int offsets into bary
    bary: np.ndarray  # (N, 3) barycentric points of all pieces, piece after piece

    def __len__(self) -> int:
        return len(self.face)

    @property
    def counts(self) -> np.ndarray:
        """(p,) number of points of every piece."""
        return np.diff(self.start)

    def to_list(self) -> list[Piece]:
        st = self.start.tolist()
        return [Piece(f, (a, b), self.bary[st[p]:st[p + 1]])
                for p, (f, (a, b)) in enumerate(zip(self.face.tolist(), self.ends.tolist(),
                                                    strict=True))]

    @classmethod
    def from_list(cls, pieces: list[Piece]) -> PieceArrays:
        counts = np.fromiter((len(p.bary) for p in pieces), dtype=np.int64, count=len(pieces))
        return cls(np.fromiter((p.face for p in pieces), dtype=np.int64, count=len(pieces)),
                   np.array([p.ends for p in pieces], dtype=np.int64).reshape(-1, 2),
                   np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
                   np.concatenate([p.bary for p in pieces]) if pieces else np.zeros((0, 3)))


def edge_crossings(mesh: Mesh, tex: StripeTexture) -> Crossings:
    i, j = mesh.edges[:, 0], mesh.edges[:, 1]
    P = tex.period
    ni = tex.level_index[i]
    nj = tex.level_index[j] + tex.shift
    lo, hi = np.minimum(ni, nj), np.maximum(ni, nj)
    count = hi - lo
    edge = np.repeat(np.arange(mesh.n_edges), count)
    first = np.repeat(lo + 1, count)
    offs = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    level = first + offs
    a = tex.value[i][edge]
    b = (tex.value[j] + P * tex.shift)[edge]
    t = (tex.level + level * P - a) / (b - a)
    start = np.cumsum(count) - count
    return Crossings(edge, level.astype(np.int64), t, CrossingIndex(start, lo + 1, count),
                     start, lo + 1)


def face_pieces(mesh: Mesh, tex: StripeTexture, cross: Crossings) -> list[Piece]:
    """Every level-curve piece of every face."""
    return piece_arrays(mesh, tex, cross).to_list()


def piece_arrays(mesh: Mesh, tex: StripeTexture, cross: Crossings) -> PieceArrays:
    """``face_pieces`` as flat arrays: first the regular faces crossed by one level on two
    edges, then every other face in face order."""
    Mb = lifted_bands(tex, mesh)
    sface, sends, sbary, rest = _simple_pieces(mesh, tex, cross, Mb)
    f, m, n, x, sv = _rest_ends(mesh, tex, cross, Mb, rest)
    reg = tex.face_k[f] == 0
    # a level crosses a regular face on exactly two edges: pair its two ends, pieces in the
    # order of their first end (edge m, then level) within each face
    rf, rm, rn, rx, rs = f[reg], m[reg], n[reg], x[reg], sv[reg]
    o = np.lexsort((rm, rn, rf))
    rf, rm, rn, rx, rs = rf[o], rm[o], rn[o], rx[o], rs[o]
    new = np.ones(len(rf), dtype=bool)
    new[1:] = (rf[1:] != rf[:-1]) | (rn[1:] != rn[:-1])
    g0 = np.flatnonzero(new)
    size = np.diff(np.append(g0, len(rf)))
    if (size != 2).any():
        g = int(g0[np.flatnonzero(size != 2)[0]])
        raise TraceError(f"internal: level {int(rn[g])} crosses face {int(rf[g])} "
                         f"{int(size[size != 2][0])} times")
    g0 = g0[np.lexsort((rn[g0], rm[g0], rf[g0]))]
    reg_face = rf[g0]
    reg_ends = np.column_stack([rx[g0], rx[g0 + 1]])
    reg_bary = np.stack([_bary_of(rs[g0]), _bary_of(rs[g0 + 1])], axis=1)
    # singular faces, from their ends (face, level n, boundary parameter s, crossing id)
    si = np.flatnonzero(~reg)
    sing_faces = rest[tex.face_k[rest] != 0]
    s_face, s_ends, s_count, s_bary = _singular_arrays(
        sing_faces, lifted_values(tex, mesh), tex, np.searchsorted(sing_faces, f[si]), n[si],
        sv[si], x[si])
    # merge the regular and singular pieces in face order (a face is one or the other)
    at_reg = np.searchsorted(s_face, reg_face, side="left") + np.arange(len(reg_face))
    is_reg = np.zeros(len(reg_face) + len(s_face), dtype=bool)
    is_reg[at_reg] = True
    at_sing = np.flatnonzero(~is_reg)
    face = np.empty(len(is_reg), dtype=np.int64)
    face[at_reg], face[at_sing] = reg_face, s_face
    pends = np.empty((len(is_reg), 2), dtype=np.int64)
    pends[at_reg], pends[at_sing] = reg_ends, s_ends
    count = np.full(len(is_reg), 2, dtype=np.int64)
    count[at_sing] = s_count
    start = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
    bary = np.empty((int(start[-1]), 3))
    bary[start[at_reg]] = reg_bary[:, 0]
    bary[start[at_reg] + 1] = reg_bary[:, 1]
    pt = np.repeat(start[at_sing], s_count) + (np.arange(len(s_bary))
                                               - np.repeat(np.cumsum(s_count) - s_count, s_count))
    bary[pt] = s_bary
    ns = len(sface)
    return PieceArrays(np.concatenate([sface, face]), np.concatenate([sends, pends]),
                       np.concatenate([np.arange(0, 2 * ns, 2), 2 * ns + start]),
                       np.concatenate([sbary.reshape(-1, 3), bary]))


def _rest_ends(mesh: Mesh, tex: StripeTexture, cross: Crossings, Mb: np.ndarray,
               rest: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every boundary end of the level curves in the faces ``rest``, ordered by face, face
    edge m and face-local level n: (face, m, n, crossing id, boundary parameter s = m + t)."""
    a, b = Mb[rest, :3], Mb[rest, 1:]
    cnt = np.abs(b - a).ravel()  # levels lo + 1 .. lo + cnt cross face edge m
    k = int(cnt.sum())
    fm = np.repeat(np.arange(3 * len(rest)), cnt)
    n = np.repeat(np.minimum(a, b).ravel() + 1, cnt) + (np.arange(k)
                                                        - np.repeat(np.cumsum(cnt) - cnt, cnt))
    f, m = rest[fm // 3], fm % 3
    sign = mesh.face_signs[f, m]
    e = mesh.face_edges[f, m]
    base = np.where(sign > 0, tex.corner_lift[f, m], tex.corner_lift[f, m + 1])
    off = n - base - cross.first[e]
    have = np.diff(np.append(cross.start, len(cross.t)))[e]
    missing = (off < 0) | (off >= have)
    if missing.any():
        q = int(np.flatnonzero(missing)[0])
        raise TraceError(f"internal: crossing of level {int(n[q])} missing on edge {int(e[q])}")
    x = cross.start[e] + off
    t = np.where(sign > 0, cross.t[x], 1.0 - cross.t[x])
    return f, m, n, x, m + t


def _bary_of(s: np.ndarray) -> np.ndarray:
    """Barycentric points at boundary parameters s ∈ [0, 3) (edge m = ⌊s⌋ from corner m)."""
    m = np.minimum(s.astype(np.int64), 2)
    t = s - m
    out = np.zeros((len(s), 3))
    rows = np.arange(len(s))
    out[rows, m] = 1.0 - t
    out[rows, (m + 1) % 3] = t
    return out


def _simple_pieces(mesh: Mesh, tex: StripeTexture, cross: Crossings, Mb: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pieces of the regular faces crossed by one level on two edges (most faces when P
    exceeds the edge length): (face (s,), ends (s, 2), bary (s, 2, 3)), and the ids of the
    other faces that hold any piece."""
    count = np.abs(np.diff(Mb, axis=1))  # (F, 3) crossings per face edge
    total = count.sum(axis=1)
    simple = (tex.face_k == 0) & (count.max(axis=1) <= 1) & (total == 2)
    rest = np.nonzero(~simple & ((total > 0) | (tex.face_k != 0)))[0]
    f = np.nonzero(simple)[0]
    if not len(f):
        return f, np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2, 3)), rest
    # the two crossed edges in order: all but the one edge not crossed (as a stable argsort
    # of ~has would list them)
    ms = _OTHER_TWO[np.argmin(count[f] == 1, axis=1)]
    rows = np.arange(len(f))[:, None]
    sign = mesh.face_signs[f[:, None], ms]
    e = mesh.face_edges[f[:, None], ms]
    n = np.maximum(Mb[f[:, None], ms], Mb[f[:, None], ms + 1])
    base = np.where(sign > 0, tex.corner_lift[f[:, None], ms], tex.corner_lift[f[:, None],
                                                                             ms + 1])
    x = cross.start[e] + (n - base - cross.first[e])
    t = np.where(sign > 0, cross.t[x], 1.0 - cross.t[x])
    bary = np.zeros((len(f), 2, 3))
    bary[rows, [[0, 1]], ms] = 1.0 - t
    bary[rows, [[0, 1]], (ms + 1) % 3] = t
    return f, x.astype(np.int64), bary, rest


_OTHER_TWO = np.array([[1, 2], [0, 2], [0, 1]], dtype=np.int64)  # edges but m, in order


class _Polar:
    """Knöppel's interpolant on the singular faces in polar form about their barycentres, one
    row per face: α = lin(c) + P k ψ + ρ D(ψ). Every method takes a face row per sample."""

    def __init__(self, k: np.ndarray, A: np.ndarray, P: float):
        self.k, self.P = k, P
        self.hat = np.column_stack([A[:, 0], A[:, 1] - P * k / 3.0, A[:, 2] - 2.0 * P * k / 3.0])
        # per face, as the mean of a 3-vector (the same rounding whatever the number of faces):
        # NumPy sums a 3-vector left to right (test_trace_rounding pins that this is its mean)
        h = self.hat
        self.lin_c = ((h[:, 0] + h[:, 1]) + h[:, 2]) / 3.0
        self.dmax = np.max(np.abs(h - self.lin_c[:, None]), axis=1)

    def D(self, row: np.ndarray, psi: np.ndarray) -> np.ndarray:
        s = 3.0 * np.mod(psi, 1.0)
        m = np.minimum(s.astype(np.int64), 2)
        t = s - m
        return (1.0 - t) * self.hat[row, m] + t * self.hat[row, (m + 1) % 3] - self.lin_c[row]

    def rho(self, row: np.ndarray, L: np.ndarray, psi: np.ndarray) -> np.ndarray:
        d = self.D(row, psi)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (L - self.lin_c[row] - (self.P * self.k[row]) * psi) / d

    def bary(self, row: np.ndarray, L: np.ndarray, psi: np.ndarray) -> np.ndarray:
        s = 3.0 * np.mod(psi, 1.0)
        m = np.minimum(s.astype(np.int64), 2)
        t = s - m
        e = np.zeros((len(psi), 3))
        rows = np.arange(len(psi))
        e[rows, m] = 1.0 - t
        e[rows, (m + 1) % 3] += t
        r = np.clip(self.rho(row, L, psi), 0.0, 1.0)[:, None]
        return 1.0 / 3.0 + r * (e - 1.0 / 3.0)


def _singular_arrays(faces: np.ndarray, A: np.ndarray, tex: StripeTexture, fi: np.ndarray,
                     n: np.ndarray, s: np.ndarray, x: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pieces of the singular faces ``faces`` (in that order) from their boundary ends: end e
    is on face row fi[e] (ends grouped by face), level n[e], boundary parameter s[e], crossing
    x[e]. Returns (face (p,), ends (p, 2), point count (p,), bary (N, 3)).

    Each end of lifted level n sits at ψ = q + s/3 for the lift q; the centre at ψ0. Along the
    lifted level n of an end, sorted by (ψ, id), a curve may join the end to each neighbour: it
    does where ρ half-way lies in [0, 1], once per pair of ends (the first seen)."""
    if not len(fi):
        return (faces[:0], np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64),
                np.zeros((0, 3)))
    P = tex.period
    k = tex.face_k[faces]
    pol = _Polar(k, A[faces], P)
    Q = np.ceil(pol.dmax / (P * np.abs(k)) + 1.0).astype(np.int64) + 1
    # every end of every lifted level: group (face row, lifted level), psi, crossing id
    reps = 2 * Q[fi] + 1
    e_of = np.repeat(np.arange(len(fi)), reps)
    q = np.arange(len(e_of)) - np.repeat(np.cumsum(reps) - reps, reps) - Q[fi][e_of]
    g_row, g_lev = fi[e_of], n[e_of] + k[fi][e_of] * q
    psi = q + s[e_of] / 3.0
    ids = x[e_of]
    # the centre of every (face row, level) of an end
    L_e = tex.level + n * P
    cf, first = np.unique(np.column_stack([fi, n]), axis=0, return_index=True)
    psi0 = (L_e[first] - pol.lin_c[cf[:, 0]]) / (P * k[cf[:, 0]])
    g_row = np.concatenate([g_row, cf[:, 0]])
    g_lev = np.concatenate([g_lev, cf[:, 1]])
    psi = np.concatenate([psi, psi0])
    ids = np.concatenate([ids, np.full(len(cf), CENTRE, dtype=np.int64)])
    own = np.flatnonzero(q == 0)  # entry of end e at its own level: own[e] (q = 0 once each)
    lev0 = g_lev.min() if len(g_lev) else 0
    key = g_row * (int(g_lev.max() - lev0) + 1 if len(g_lev) else 1) + (g_lev - lev0)
    order = np.lexsort((ids, psi, key))
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    at = rank[own]  # sorted place of every end's own entry
    # candidates in the order (end, before, after); a neighbour must share the group
    nb = np.stack([at - 1, at + 1], axis=1).ravel()
    ce = np.repeat(np.arange(len(fi)), 2)
    inside = (nb >= 0) & (nb < len(order))
    inside[inside] = key[order[nb[inside]]] == key[order[at[ce[inside]]]]
    ce, nb = ce[inside], order[nb[inside]]
    row, L = fi[ce], L_e[ce]
    p_own, p_nb = psi[own[ce]], psi[nb]
    xs, ys = x[ce], ids[nb]
    mid = pol.rho(row, L, 0.5 * (np.minimum(p_own, p_nb) + np.maximum(p_own, p_nb)))
    ok = (mid >= 0.0) & (mid <= 1.0)
    # once per pair of ends of a face: the first candidate that passes
    lo_id = np.where(ys == CENTRE, xs, np.minimum(xs, ys))
    hi_id = np.where(ys == CENTRE, CENTRE, np.maximum(xs, ys))
    c = np.flatnonzero(ok)
    _, firsts = np.unique(np.column_stack([row[c], lo_id[c], hi_id[c]]), axis=0,
                          return_index=True)
    c = c[np.sort(firsts)]
    row, L, p_own, p_nb, xs, ys, se = row[c], L[c], p_own[c], p_nb[c], xs[c], ys[c], s[ce[c]]
    # sample each curve as np.linspace(p_own, p_nb, count) does
    count = np.maximum(6, np.ceil(np.abs(p_nb - p_own) * SAMPLES_PER_TURN).astype(np.int64) + 1)
    start = np.cumsum(count) - count
    cur = np.repeat(np.arange(len(c)), count)
    ramp = (np.arange(len(cur)) - start[cur]).astype(float)
    samples = ramp * ((p_nb - p_own) / (count - 1))[cur] + p_own[cur]
    last = start + count - 1
    samples[last] = p_nb
    bary = pol.bary(row[cur], L[cur], samples)
    bary[start] = _bary_of(se)  # exact ends: the shared edge crossings
    bary[last] = _bary_of(3.0 * np.mod(p_nb, 1.0))
    bary[last[ys == CENTRE]] = 1.0 / 3.0
    return faces[row], np.column_stack([xs, ys]), count, bary
