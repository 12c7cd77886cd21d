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
    # singular faces one by one, from their ends (level n, boundary parameter s, crossing id)
    A = lifted_values(tex, mesh)
    sing_faces = rest[tex.face_k[rest] != 0]
    si = np.flatnonzero(~reg)
    lo = np.searchsorted(f[si], sing_faces, side="left").tolist()
    hi = np.searchsorted(f[si], sing_faces, side="right").tolist()
    ends = list(zip(n[si].tolist(), sv[si].tolist(), x[si].tolist(), strict=True))
    sing = [p for ff, a, b in zip(sing_faces.tolist(), lo, hi, strict=True)
            for p in _singular_pieces(ff, int(tex.face_k[ff]), A[ff], ends[a:b], tex)]
    # merge the regular and singular pieces in face order (a face is one or the other)
    s_face = np.array([p.face for p in sing], dtype=np.int64)
    at_reg = np.searchsorted(s_face, reg_face, side="left") + np.arange(len(reg_face))
    is_reg = np.zeros(len(reg_face) + len(sing), dtype=bool)
    is_reg[at_reg] = True
    at_sing = np.flatnonzero(~is_reg)
    face = np.empty(len(is_reg), dtype=np.int64)
    face[at_reg], face[at_sing] = reg_face, s_face
    pends = np.empty((len(is_reg), 2), dtype=np.int64)
    pends[at_reg] = reg_ends
    pends[at_sing] = np.array([p.ends for p in sing], dtype=np.int64).reshape(-1, 2)
    count = np.full(len(is_reg), 2, dtype=np.int64)
    count[at_sing] = [len(p.bary) for p in sing]
    start = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
    bary = np.empty((int(start[-1]), 3))
    bary[start[at_reg]] = reg_bary[:, 0]
    bary[start[at_reg] + 1] = reg_bary[:, 1]
    for p, q in zip(sing, start[at_sing].tolist(), strict=True):
        bary[q:q + len(p.bary)] = p.bary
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
    """``_bary`` of every boundary parameter in s (the same arithmetic, vectorised)."""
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
    has = count[f] == 1
    ms = np.argsort(~has, axis=1, kind="stable")[:, :2]  # the two crossed edges, in order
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


def _bary(s: float) -> np.ndarray:
    """Barycentric point at boundary parameter s ∈ [0, 3) (edge m = ⌊s⌋ from corner m)."""
    m = min(int(s), 2)
    t = s - m
    out = np.zeros(3)
    out[m] = 1.0 - t
    out[(m + 1) % 3] = t
    return out


class _Polar:
    """Knöppel's interpolant on one singular face in polar form about the barycentre."""

    def __init__(self, k: int, A: np.ndarray, P: float):
        self.k, self.P = k, P
        self.hat = np.array([A[0], A[1] - P * k / 3.0, A[2] - 2.0 * P * k / 3.0])
        self.lin_c = float(self.hat.mean())
        self.dmax = float(np.max(np.abs(self.hat - self.lin_c)))

    def D(self, psi: np.ndarray) -> np.ndarray:
        s = 3.0 * np.mod(psi, 1.0)
        m = np.minimum(s.astype(np.int64), 2)
        t = s - m
        return (1.0 - t) * self.hat[m] + t * self.hat[(m + 1) % 3] - self.lin_c

    def rho(self, L: float, psi: np.ndarray) -> np.ndarray:
        d = self.D(psi)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (L - self.lin_c - self.P * self.k * psi) / d

    def bary(self, L: float, psi: np.ndarray) -> np.ndarray:
        s = 3.0 * np.mod(psi, 1.0)
        m = np.minimum(s.astype(np.int64), 2)
        t = s - m
        e = np.zeros((len(psi), 3))
        rows = np.arange(len(psi))
        e[rows, m] = 1.0 - t
        e[rows, (m + 1) % 3] += t
        r = np.clip(self.rho(L, psi), 0.0, 1.0)[:, None]
        return 1.0 / 3.0 + r * (e - 1.0 / 3.0)


def _singular_pieces(f: int, k: int, A: np.ndarray, ends: list[tuple[int, float, int]],
                     tex: StripeTexture) -> list[Piece]:
    P = tex.period
    pol = _Polar(k, A, P)
    window = pol.dmax / (P * abs(k)) + 1.0
    Q = int(np.ceil(window)) + 1
    # every end of every lifted level: (lifted level, psi, crossing id or CENTRE)
    by_level: dict[int, list[tuple[float, int]]] = {}
    for n, s, x in ends:
        for q in range(-Q, Q + 1):
            by_level.setdefault(n + k * q, []).append((q + s / 3.0, x))
    # candidate curves: from each end to its neighbours in psi along the same lifted level
    cand: list[tuple[int, float, float, float, int, int, float]] = []
    for e, (n, s, x) in enumerate(ends):
        L = tex.level + n * P
        lst = list(by_level[n])
        psi0 = (L - pol.lin_c) / (P * k)
        lst.append((psi0, CENTRE))
        lst.sort()
        idx = next(a for a, (psi, y) in enumerate(lst) if y == x and abs(psi - s / 3.0) < 1e-12)
        for nb in (idx - 1, idx + 1):
            if 0 <= nb < len(lst):
                cand.append((e, L, lst[idx][0], lst[nb][0], x, lst[nb][1], s))
    if not cand:
        return []
    # a candidate is a curve where it stays inside the face (0 ≤ ρ ≤ 1 half-way)
    p0 = np.array([c[2] for c in cand])
    p1 = np.array([c[3] for c in cand])
    mid = pol.rho(np.array([c[1] for c in cand]), 0.5 * (np.minimum(p0, p1)
                                                         + np.maximum(p0, p1)))
    keep: list[tuple[int, float, float, float, int, int, float]] = []
    seen: set[tuple[int, int]] = set()
    for c, r in zip(cand, mid.tolist(), strict=True):
        if not (0.0 <= r <= 1.0):
            continue
        x, y = c[4], c[5]
        key = (min(x, y), max(x, y)) if y != CENTRE else (x, CENTRE)
        if key in seen:
            continue
        seen.add(key)
        keep.append(c)
    psis = []
    for _, _, pa, pb, _, _, _ in keep:
        nsamp = max(6, int(np.ceil(abs(pb - pa) * SAMPLES_PER_TURN)) + 1)
        psis.append(np.linspace(pa, pb, nsamp))
    lens = [len(p) for p in psis]
    pts_all = pol.bary(np.repeat([c[1] for c in keep], lens), np.concatenate(psis))
    pieces: list[Piece] = []
    at = 0
    for c, m in zip(keep, lens, strict=True):
        _, _, _, pb, x, y, s = c
        pts = pts_all[at:at + m]
        at += m
        pts[0] = _bary(s)  # exact ends: the shared edge crossings
        pts[-1] = 1.0 / 3.0 if y == CENTRE else _bary(3.0 * (pb % 1.0))
        pieces.append(Piece(f, (x, y), pts))
    return pieces
