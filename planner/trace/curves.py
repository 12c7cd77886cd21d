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

from dataclasses import dataclass

import numpy as np

from planner.mesh.record import Mesh
from planner.trace.texture import StripeTexture, TraceError, lifted_bands, lifted_values

CENTRE = -1
SAMPLES_PER_TURN = 48


@dataclass
class Crossings:
    edge: np.ndarray  # (X,) edge id
    level: np.ndarray  # (X,) level number in the frame of the edge's first vertex
    t: np.ndarray  # (X,) position from edges[e, 0]
    lookup: dict[tuple[int, int], int]
    start: np.ndarray  # (E,) id of each edge's first crossing (ids run by edge, then level)
    first: np.ndarray  # (E,) level of each edge's first crossing


@dataclass
class Piece:
    face: int
    ends: tuple[int, int]  # crossing ids or CENTRE
    bary: np.ndarray  # (K, 3) barycentric points from ends[0] to ends[1]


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
    lookup = {(int(e), int(n)): x for x, (e, n) in enumerate(zip(edge, level, strict=True))}
    start = np.cumsum(count) - count
    return Crossings(edge, level.astype(np.int64), t, lookup, start, lo + 1)


def face_pieces(mesh: Mesh, tex: StripeTexture, cross: Crossings) -> list[Piece]:
    """Every level-curve piece of every face."""
    A = lifted_values(tex, mesh)
    M = lifted_bands(tex, mesh).tolist()
    signs = mesh.face_signs.tolist()
    fedges = mesh.face_edges.tolist()
    lift = tex.corner_lift.tolist()
    kf = tex.face_k.tolist()
    ct = cross.t.tolist()
    pieces, rest = _simple_pieces(mesh, tex, cross)
    for f in rest.tolist():
        ends = []  # (face-local level, boundary parameter s, crossing id)
        Mf = M[f]
        for m in range(3):
            a, b = Mf[m], Mf[m + 1]
            if a == b:
                continue
            sign = signs[f][m]
            e = fedges[f][m]
            base = lift[f][m] if sign > 0 else lift[f][m + 1]
            for n in range(min(a, b) + 1, max(a, b) + 1):
                x = cross.lookup.get((e, n - base))
                if x is None:
                    raise TraceError(f"internal: crossing of level {n} missing on edge {e}")
                t = ct[x] if sign > 0 else 1.0 - ct[x]
                ends.append((n, m + t, x))
        k = kf[f]
        if not ends and k == 0:
            continue
        if k == 0:
            groups: dict[int, list[tuple[float, int]]] = {}
            for n, s, x in ends:
                groups.setdefault(n, []).append((s, x))
            for n, g in groups.items():
                if len(g) != 2:
                    raise TraceError(f"internal: level {n} crosses face {f} {len(g)} times")
                (s0, x0), (s1, x1) = g
                pieces.append(Piece(f, (x0, x1), np.array([_bary(s0), _bary(s1)])))
        else:
            pieces.extend(_singular_pieces(f, k, A[f], ends, tex))
    return pieces


def _simple_pieces(mesh: Mesh, tex: StripeTexture, cross: Crossings
                   ) -> tuple[list[Piece], np.ndarray]:
    """Pieces of the regular faces crossed by at most one level (vectorised; most faces when
    P exceeds the edge length) and the ids of the faces left for the general loop."""
    Mb = lifted_bands(tex, mesh)
    count = np.abs(np.diff(Mb, axis=1))  # (F, 3) crossings per face edge
    total = count.sum(axis=1)
    simple = (tex.face_k == 0) & (count.max(axis=1) <= 1) & (total == 2)
    rest = np.nonzero(~simple & ((total > 0) | (tex.face_k != 0)))[0]
    f = np.nonzero(simple)[0]
    if not len(f):
        return [], rest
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
    pieces = [Piece(int(ff), (int(a), int(b)), bb)
              for ff, (a, b), bb in zip(f.tolist(), x.tolist(), bary, strict=True)]
    return pieces, rest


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
    pieces: list[Piece] = []
    seen: set[tuple[int, int]] = set()
    for n, s, x in ends:
        L = tex.level + n * P
        lst = list(by_level[n])
        psi0 = (L - pol.lin_c) / (P * k)
        lst.append((psi0, CENTRE))
        lst.sort()
        idx = next(a for a, (psi, y) in enumerate(lst) if y == x and abs(psi - s / 3.0) < 1e-12)
        for nb in (idx - 1, idx + 1):
            if nb < 0 or nb >= len(lst):
                continue
            pa, pb = sorted((lst[idx][0], lst[nb][0]))
            mid = pol.rho(L, np.array([0.5 * (pa + pb)]))[0]
            if not (0.0 <= mid <= 1.0):
                continue
            y = lst[nb][1]
            key = (min(x, y), max(x, y)) if y != CENTRE else (x, CENTRE)
            if key in seen:
                continue
            seen.add(key)
            nsamp = max(6, int(np.ceil(abs(pb - pa) * SAMPLES_PER_TURN)) + 1)
            psi = np.linspace(lst[idx][0], lst[nb][0], nsamp)
            pts = pol.bary(L, psi)
            pts[0] = _bary(s)  # exact ends: the shared edge crossings
            pts[-1] = 1.0 / 3.0 if y == CENTRE else _bary(3.0 * (lst[nb][0] % 1.0))
            pieces.append(Piece(f, (x, y), pts))
    return pieces
