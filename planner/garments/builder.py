"""Tube meshes from a skeleton: rings swept along centrelines, split at crotches, closed by caps.

Conventions: lengths in millimetres. A *ring* is a closed list of vertex ids that goes
counter-clockwise about its tube's direction ``T`` (right-handed frame ``e1, e2, T``: a vertex at
angle θ sits at ``c + rx cos θ e1 + ry sin θ e2``). Faces between a ring and the next one along
``T`` are ``(a_i, a_i+1, b)`` / ``(a_i, b_j+1, b_j)``, so every face is counter-clockwise about
the outward normal, as ``planner.mesh.record`` expects.

A split divides a ring along a *seam* across its cross-section (parallel to ``e2`` at offset
``x`` along ``e1``): the two crotch vertices nearest the seam line stay on the ring, new seam
vertices are added between them (raised along ``T``, the crotch), and each side of the ring plus
the seam becomes the first ring of a child tube. Every seam edge then borders one face of each
child and every crotch vertex keeps a single fan: the result stays manifold with no faces added
at the junction itself. Taubin smoothing (``smooth``) rounds the creases a junction leaves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.garments.tolerances import MIN_RADIUS, PARALLEL_SINE, STRAIGHT_BEND, TURN_FLOOR


@dataclass
class Ring:
    """A ring of the mesh under construction and the frame of the tube it belongs to."""

    ids: np.ndarray  # vertex ids, counter-clockwise about ``direction``
    centre: np.ndarray
    direction: np.ndarray  # unit T
    e1: np.ndarray  # unit, ⟂ T; e2 = T × e1
    radii: tuple[float, float]  # (along e1, along e2)

    @property
    def e2(self) -> np.ndarray:
        return np.cross(self.direction, self.e1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _transport(e1: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """``e1`` carried from tangent ``t0`` to ``t1`` by the rotation between them (no twist)."""
    axis = np.cross(t0, t1)
    s, c = np.linalg.norm(axis), float(np.dot(t0, t1))
    if s < PARALLEL_SINE:
        return e1
    k = axis / s
    rotated = e1 * c + np.cross(k, e1) * s + k * np.dot(k, e1) * (1 - c)
    return _unit(rotated - np.dot(rotated, t1) * t1)


class MeshBuilder:
    """Collects vertices and faces; every method returns the ring where the tube goes on."""

    def __init__(self, edge: float) -> None:
        self.edge = float(edge)  # target edge length, mm
        self._verts: list[np.ndarray] = []
        self._faces: list[tuple[int, int, int]] = []

    # -- low level -----------------------------------------------------------------------
    def _add(self, points: np.ndarray) -> np.ndarray:
        start = sum(len(v) for v in self._verts)
        self._verts.append(np.asarray(points, dtype=float).reshape(-1, 3))
        return np.arange(start, start + len(self._verts[-1]))

    @property
    def vertices(self) -> np.ndarray:
        return np.concatenate(self._verts) if self._verts else np.zeros((0, 3))

    @property
    def faces(self) -> np.ndarray:
        return np.array(self._faces, dtype=np.int64).reshape(-1, 3)

    def count_for(self, rx: float, ry: float) -> int:
        """Vertices around an ellipse so that its edges are about ``edge`` long (Ramanujan's
        perimeter), at least 6."""
        h = ((rx - ry) / (rx + ry)) ** 2
        perimeter = np.pi * (rx + ry) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h)))
        return max(6, int(round(perimeter / self.edge)))

    def _angles(self, ring: Ring) -> np.ndarray:
        """Each ring vertex's angle about the ring's centre, unwrapped to increase."""
        p = self.vertices[ring.ids] - ring.centre
        a = np.arctan2(p @ ring.e2 / ring.radii[1], p @ ring.e1 / ring.radii[0])
        return np.unwrap(a)

    def bridge(self, a: Ring, b: Ring) -> None:
        """Triangles between ring ``a`` and ring ``b`` further along the tube; the counts may
        differ (zipper by angle from each ring's vertex 0, which the caller aligns)."""
        ua = (self._angles(a) - self._angles(a)[0]) / (2 * np.pi)
        ub = (self._angles(b) - self._angles(b)[0]) / (2 * np.pi)
        na, nb = len(a.ids), len(b.ids)
        ua, ub = np.append(ua, 1.0), np.append(ub, 1.0)
        i = j = 0
        while i < na or j < nb:
            take_a = j >= nb or (i < na and ua[i + 1] <= ub[j + 1])
            if take_a:
                self._faces.append((int(a.ids[i]), int(a.ids[(i + 1) % na]), int(b.ids[j % nb])))
                i += 1
            else:
                self._faces.append((int(a.ids[i % na]), int(b.ids[(j + 1) % nb]), int(b.ids[j])))
                j += 1

    # -- rings ---------------------------------------------------------------------------
    def ring(self, centre, direction, e1, radii: tuple[float, float], count: int | None = None,
             phase: float = 0.0) -> Ring:
        """A new elliptical ring (an opening, or the first ring of a tube)."""
        t = _unit(np.asarray(direction, float))
        e1 = _unit(np.asarray(e1, float) - np.dot(e1, t) * t)
        n = count or self.count_for(*radii)
        th = phase + 2 * np.pi * np.arange(n) / n
        e2 = np.cross(t, e1)
        pts = (np.asarray(centre, float) + np.outer(radii[0] * np.cos(th), e1)
               + np.outer(radii[1] * np.sin(th), e2))
        return Ring(self._add(pts), np.asarray(centre, float), t, e1, tuple(map(float, radii)))

    def sweep(self, ring: Ring, path: np.ndarray, radii: np.ndarray, blend: int = 3,
              recount: bool = False, facing: np.ndarray | None = None) -> Ring:
        """Extend ``ring`` along ``path`` (points after the ring's centre) with ``radii`` (one
        ``(rx, ry)`` per point); rings are spaced as the path is, frames transported without
        twist; ``facing`` keeps every ring square to that direction instead (a sheared tube,
        e.g. a gusset that widens to one side without tilting its rings). The first ``blend``
        rings ease the vertex angles from the start ring's (uneven
        after a split) to even spacing. ``recount`` lets the vertex count follow the
        circumference after the blend (a zipper strip where it changes)."""
        path = np.asarray(path, float).reshape(-1, 3)
        radii = np.asarray(radii, float).reshape(-1, 2)
        start = self._angles(ring)
        n = len(ring.ids)
        even = start[0] + 2 * np.pi * np.arange(n) / n
        prev = ring
        centres = np.vstack([ring.centre, path])
        for s, (c, r) in enumerate(zip(path, radii, strict=True)):
            # central differences: the ring's plane halves the bend at its centre
            ahead = centres[min(s + 2, len(path))]
            tangent = _unit(ahead - centres[s]) if facing is None else _unit(facing)
            e1 = _transport(prev.e1, prev.direction, tangent)
            w = min(1.0, (s + 1) / blend) if blend > 0 else 1.0
            if recount and w >= 1.0:
                m = self.count_for(*r)
                th = start[0] + 2 * np.pi * np.arange(m) / m
            else:
                th = (1 - w) * start + w * even
            e2 = np.cross(tangent, e1)
            pts = c + np.outer(r[0] * np.cos(th), e1) + np.outer(r[1] * np.sin(th), e2)
            nxt = Ring(self._add(pts), c, tangent, e1, (float(r[0]), float(r[1])))
            self.bridge(prev, nxt)
            prev = nxt
            if recount and w >= 1.0:
                start = self._angles(prev)
                n = len(prev.ids)
                even = start[0] + 2 * np.pi * np.arange(n) / n
        return prev

    # -- junctions and ends --------------------------------------------------------------
    def split(self, ring: Ring, x: float, rise: float | None = None) -> tuple[Ring, Ring]:
        """Split ``ring`` along the seam at offset ``x`` (along ``e1``, in mm from the centre):
        returns ``(low, high)``, the child on the ``-e1`` side and the one on the ``+e1`` side.
        ``rise`` lifts the seam's middle along ``T`` (default: 0.4 edge, well below the child's
        first ring an edge further on, so no face folds over the crotch)."""
        rise = 0.4 * self.edge if rise is None else rise
        v = self.vertices
        p = v[ring.ids] - ring.centre
        px, py = p @ ring.e1, p @ ring.e2
        n = len(ring.ids)
        top = [i for i in range(n) if py[i] > 0]
        bottom = [i for i in range(n) if py[i] < 0]
        a = min(top, key=lambda i: abs(px[i] - x))  # crotch at +e2
        b = min(bottom, key=lambda i: abs(px[i] - x))  # crotch at -e2
        low = [ring.ids[(a + k) % n] for k in range((b - a) % n + 1)]  # a → (−e1 side) → b
        high = [ring.ids[(b + k) % n] for k in range((a - b) % n + 1)]  # b → (+e1 side) → a
        if len(low) < 3 or len(high) < 3:
            raise ValueError(f"split at x = {x:.1f} mm leaves a side with fewer than 3 vertices")
        pa, pb = v[ring.ids[a]], v[ring.ids[b]]
        k = max(1, int(round(np.linalg.norm(pa - pb) / self.edge)) - 1)
        f = np.arange(1, k + 1) / (k + 1)
        seam = pb + np.outer(f, pa - pb) + np.outer(rise * np.sin(np.pi * f), ring.direction)
        sid = self._add(seam)  # from b (−e2) to a (+e2)
        low_ids = np.array(low + list(sid), dtype=np.int64)
        high_ids = np.array(high + list(sid[::-1]), dtype=np.int64)
        children = []
        for ids in (low_ids, high_ids):
            # the child's ellipse spans its ring's extent across the tube (not the vertex mean,
            # which the seam's many vertices would pull toward the crotch)
            q = self.vertices[ids] - ring.centre
            x, y, t = q @ ring.e1, q @ ring.e2, q @ ring.direction
            c = (ring.centre + 0.5 * (x.min() + x.max()) * ring.e1
                 + 0.5 * (y.min() + y.max()) * ring.e2 + t.mean() * ring.direction)
            radii = (max(0.5 * float(np.ptp(x)), MIN_RADIUS),
                     max(0.5 * float(np.ptp(y)), MIN_RADIUS))
            children.append(Ring(ids, c, ring.direction, ring.e1, radii))
        return children[0], children[1]

    def cap(self, ring: Ring, length: float | None = None) -> int:
        """Close ``ring`` with a rounded cap ``length`` long (default: its mean radius);
        returns the tip (pole) vertex id."""
        r = 0.5 * (ring.radii[0] + ring.radii[1])
        length = r if length is None else length
        steps = max(2, int(round(0.5 * np.pi * r / self.edge)))
        prev = ring
        for j in range(1, steps):
            phi = 0.5 * np.pi * j / steps
            s = np.cos(phi)
            c = ring.centre + length * np.sin(phi) * ring.direction
            radii = (ring.radii[0] * s, ring.radii[1] * s)
            m = max(5, min(len(prev.ids), self.count_for(*radii)))
            th = self._angles(prev)[0] + 2 * np.pi * np.arange(m) / m
            pts = c + np.outer(radii[0] * np.cos(th), ring.e1) + np.outer(radii[1] * np.sin(th),
                                                                          ring.e2)
            nxt = Ring(self._add(pts), c, ring.direction, ring.e1, radii)
            self.bridge(prev, nxt)
            prev = nxt
        pole = int(self._add(ring.centre + length * ring.direction)[0])
        m = len(prev.ids)
        for i in range(m):
            self._faces.append((int(prev.ids[i]), int(prev.ids[(i + 1) % m]), pole))
        return pole

    # -- finishing -----------------------------------------------------------------------
    def smooth(self, iterations: int = 8, lam: float = 0.5, mu: float = -0.53) -> None:
        """Taubin smoothing (a shrink step λ and an inflate step μ per iteration) of every
        vertex off the boundary: rounds the junction creases without shrinking the garment."""
        v = self.vertices
        f = self.faces
        n = len(v)
        i = np.concatenate([f[:, 0], f[:, 1], f[:, 2], f[:, 1], f[:, 2], f[:, 0]])
        j = np.concatenate([f[:, 1], f[:, 2], f[:, 0], f[:, 0], f[:, 1], f[:, 2]])
        pairs = np.unique(np.stack([i, j], 1), axis=0)
        # boundary vertices: on an edge used by one face
        e = np.sort(np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]).reshape(-1, 2), 1)
        ue, cnt = np.unique(e, axis=0, return_counts=True)
        fixed = np.zeros(n, bool)
        fixed[ue[cnt == 1].ravel()] = True
        deg = np.bincount(pairs[:, 0], minlength=n).astype(float)
        for _ in range(iterations):
            for step in (lam, mu):
                mean = np.zeros_like(v)
                np.add.at(mean, pairs[:, 0], v[pairs[:, 1]])
                lap = mean / np.maximum(deg, 1)[:, None] - v
                lap[fixed] = 0.0
                v = v + step * lap
        self._verts = [v]


def arc_path(start: np.ndarray, direction: np.ndarray, turn_to: np.ndarray, length: float,
             bend: float, steps: int) -> np.ndarray:
    """``steps`` points along a centreline ``length`` long that leaves ``start`` along
    ``direction`` and turns by ``bend`` radians toward ``turn_to`` (a circular arc; straight
    when ``bend`` is 0). The start point itself is not included."""
    t0 = _unit(np.asarray(direction, float))
    n = np.asarray(turn_to, float) - np.dot(turn_to, t0) * t0
    s = np.linspace(0.0, length, steps + 1)[1:]
    if abs(bend) < STRAIGHT_BEND or np.linalg.norm(n) < TURN_FLOOR:
        return np.asarray(start, float) + np.outer(s, t0)
    n = _unit(n)
    radius = length / bend
    phi = s / radius
    return (np.asarray(start, float) + np.outer(radius * np.sin(phi), t0)
            + np.outer(radius * (1 - np.cos(phi)), n))


def half_axes(circumference: float, ratio: float) -> tuple[float, float]:
    """Half axes ``(a, ratio · a)`` of an ellipse with that circumference (Ramanujan's
    perimeter): the cross-section of a flat tube such as a hand or a body."""
    h = ((1 - ratio) / (1 + ratio)) ** 2
    a = circumference / (np.pi * (1 + ratio) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h))))
    return float(a), float(a * ratio)


def segment(b: MeshBuilder, ring: Ring, direction, turn_to, length: float, bend: float,
            end: tuple[float, float], *, recount: bool = False,
            drift: np.ndarray | None = None) -> Ring:
    """One tube segment after ``ring``: ``length`` long along an arc bending ``bend`` radians
    toward ``turn_to``, rings about an edge apart, half axes going linearly to ``end``;
    ``recount`` lets the vertex count follow the circumference; ``drift`` moves the centre
    sideways by that much over the length with the rings kept square to ``ring``'s direction
    (a gusset that widens to one side only)."""
    n = max(2, round(length / b.edge))
    path = arc_path(ring.centre, direction, turn_to, length, bend, n)
    f = np.linspace(0, 1, n + 1)[1:, None]
    radii = (1 - f) * np.array(ring.radii) + f * np.array(end)
    if drift is None:
        return b.sweep(ring, path, radii, recount=recount)
    return b.sweep(ring, path + f * np.asarray(drift, float), radii, recount=recount,
                   facing=ring.direction)
