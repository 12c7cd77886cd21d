"""Bulk rasterisation with NumPy for the plan's pictures: triangles with a z-buffer, wide lines,
square and round markers. No Python loop runs per primitive, so 100k faces cost a few array
passes (issue 16: the per-face Pillow loop took seconds).

Conventions, shared by every function here:

* Image coordinates: x to the right, y down, in pixels; pixel (row r, column c) is the unit
  square ``[c, c+1) × [r, r+1)`` with its centre at ``(c + ½, r + ½)``. Pixels are addressed
  flat as ``r · width + c``. Whatever falls outside the image is clipped.
* A triangle covers a pixel when the pixel centre lies inside it or on its boundary (every
  barycentric ≥ −``EDGE_EPS``), so two triangles sharing an edge leave no gap between them.
  Barycentrics ``(l0, l1, l2)`` are those of the centre: ``l0 + l1 + l2 = 1`` and
  ``Σ l_k p_k`` is the centre. Degenerate triangles (zero area on screen) cover nothing.
* Depth is given at the corners and interpolated linearly; where several triangles cover a
  pixel the least depth wins (ties: the lowest-numbered triangle). A constant depth per
  triangle makes this the painter's algorithm (nearer-keyed triangles drawn last).
* A line of width w is stepped along its major axis (x when ``|dx| ≥ |dy|``): every column
  (row) whose pixels hold a point of the segment gets the w pixels across the minor axis whose
  centres lie in ``[m − w/2, m + w/2)``, m the segment's minor coordinate at that column's
  centre (clamped to the segment's ends). So a line is exactly w pixels thick across its
  minor axis, has no gaps, and a segment shorter than a pixel still marks its pixel.
* A marker of radius ρ at (x, y) covers the pixels whose offset ``(Δc, Δr)`` from the pixel
  holding (x, y) has ``max(|Δc|, |Δr|) ≤ ρ`` (square) or ``Δc² + Δr² ≤ ρ (ρ + ½)`` (round).
  For ρ ≤ 4 these are the pixels Pillow's ``rectangle`` and ``ellipse`` fill in the box
  ``[x − ρ, y − ρ, x + ρ, y + ρ]`` (tested), so the markers look as they did when drawn one
  by one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.export.tolerances import DEGENERATE_AREA, EDGE_SLACK

EDGE_EPS = EDGE_SLACK  # barycentric slack: a centre on a shared edge belongs to both triangles
CHUNK = 2_000_000  # candidate pixels per pass (bounds memory)


@dataclass
class Coverage:
    """Nearest triangle per pixel (−1 = none) and, when asked for, barycentrics there."""

    face: np.ndarray  # (height, width) int64
    bary: np.ndarray | None  # (height, width, 3) float, 0 where face == −1


def cover_triangles(x: np.ndarray, y: np.ndarray, depth: np.ndarray, width: int, height: int,
                    *, bary: bool = False) -> Coverage:
    """Rasterise triangles ``(x[f], y[f])`` (each (F, 3) pixel coordinates) with a z-buffer on
    ``depth`` ((F, 3) per corner, or (F,) per triangle)."""
    x = np.asarray(x, dtype=float).reshape(-1, 3)
    y = np.asarray(y, dtype=float).reshape(-1, 3)
    depth = np.asarray(depth, dtype=float)
    if depth.ndim == 1:
        depth = np.repeat(depth[:, None], 3, axis=1)
    if not (len(x) == len(y) == len(depth)):
        raise ValueError(f"cover_triangles: x, y and depth hold {len(x)}, {len(y)} and "
                         f"{len(depth)} triangles; give one row per triangle to each")
    W, H = int(width), int(height)
    xs, ys = np.ascontiguousarray(x.T), np.ascontiguousarray(y.T)  # (3, F): fast columns
    # pixel-centre bounds of every triangle (column-wise min/max: faster than axis=1)
    c0 = _clip_int(np.ceil(np.minimum(np.minimum(xs[0], xs[1]), xs[2]) - 0.5), 0, W)
    c1 = _clip_int(np.floor(np.maximum(np.maximum(xs[0], xs[1]), xs[2]) - 0.5), -1, W - 1)
    r0 = _clip_int(np.ceil(np.minimum(np.minimum(ys[0], ys[1]), ys[2]) - 0.5), 0, H)
    r1 = _clip_int(np.floor(np.maximum(np.maximum(ys[0], ys[1]), ys[2]) - 0.5), -1, H - 1)
    on = np.flatnonzero((c1 >= c0) & (r1 >= r0))
    face = np.full((H, W), -1, dtype=np.int64)
    out = np.zeros((H, W, 3)) if bary else None
    if len(on) == 0:
        return Coverage(face, out)
    # work in the window the triangles reach: the buffers (and their first-touch cost) shrink
    # to the drawing, e.g. a quarter of the square for a tall tube
    cw, rw = int(c0[on].min()), int(r0[on].min())
    w, h = int(c1[on].max()) - cw + 1, int(r1[on].max()) - rw + 1
    coef, keep = _plane_coefficients(xs[:, on] - cw, ys[:, on] - rw,
                                     np.ascontiguousarray(depth[on].T))
    rows = np.where(keep, r1[on] - r0[on] + 1, 0)
    span = _row_spans(coef, r0[on] - rw, rows, w)
    zbuf = np.full(h * w, np.inf)
    fbuf = np.full(h * w, -1, dtype=np.int64)
    bbuf = np.zeros((h * w, 3)) if bary else None
    for part in _chunks(span.count):
        _cover_chunk(span, part, coef, w, zbuf, fbuf, bbuf)
    hit = fbuf >= 0
    fbuf[hit] = on[fbuf[hit]]  # window ids back to the caller's triangle ids
    face[rw:rw + h, cw:cw + w] = fbuf.reshape(h, w)
    if out is not None:
        out[rw:rw + h, cw:cw + w] = bbuf.reshape(h, w, 3)
    return Coverage(face, out)


def _clip_int(a: np.ndarray, lo: int, hi: int) -> np.ndarray:
    return np.clip(a, lo, hi).astype(np.int64)


def _plane_coefficients(x: np.ndarray, y: np.ndarray, depth: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(12, F) affine maps (a, b, c) with value = a·px + b·py + c for l1, l2, depth and l0,
    from (3, F) corner coordinates, and which triangles have area on screen."""
    ax, ay = x[0], y[0]
    bx, by = x[1] - ax, y[1] - ay
    cx, cy = x[2] - ax, y[2] - ay
    den = bx * cy - by * cx
    keep = np.abs(den) > DEGENERATE_AREA
    inv = 1.0 / np.where(keep, den, 1.0)
    a1, b1 = cy * inv, -cx * inv
    a2, b2 = -by * inv, bx * inv
    c1 = -(a1 * ax + b1 * ay)
    c2 = -(a2 * ax + b2 * ay)
    dz1, dz2 = depth[1] - depth[0], depth[2] - depth[0]
    coef = np.stack([a1, b1, c1, a2, b2, c2, dz1 * a1 + dz2 * a2, dz1 * b1 + dz2 * b2,
                     depth[0] + dz1 * c1 + dz2 * c2, -a1 - a2, -b1 - b2, 1.0 - c1 - c2])
    return coef, keep


@dataclass
class _Spans:
    """Per (triangle, pixel row) pair: the triangle, the flat id of its first pixel in the row,
    how many pixels follow, and the depth at the first one and its step per pixel."""

    face: np.ndarray
    first: np.ndarray
    count: np.ndarray
    depth: np.ndarray
    step: np.ndarray


def _row_spans(coef: np.ndarray, r0: np.ndarray, rows: np.ndarray, W: int) -> _Spans:
    """The pixels of every triangle, row by row: on the line through a row's pixel centres
    each barycentric l_k = A_k·px + B_k is ≥ −EDGE_EPS on a half-line; the triangle's chord
    is their intersection (the three A_k sum to 0, so a chord is bounded on both sides)."""
    f = np.repeat(np.arange(len(rows)), rows)
    row = r0[f] + np.arange(len(f)) - np.repeat(np.cumsum(rows) - rows, rows)
    py = row + 0.5
    lo = np.full(len(f), -np.inf)
    hi = np.full(len(f), np.inf)
    for a, b, c in ((0, 1, 2), (3, 4, 5), (9, 10, 11)):  # l1, l2, l0
        A = coef[a][f]
        B = coef[b][f] * py + coef[c][f] + EDGE_EPS
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = -B / A
        lo = np.where(A > 0, np.maximum(lo, bound), lo)
        hi = np.where(A < 0, np.minimum(hi, bound), hi)
        hi = np.where((A == 0) & (B < 0), -np.inf, hi)  # a level edge the row misses
    c_lo = _clip_int(np.ceil(lo - 0.5), 0, W)
    c_hi = _clip_int(np.floor(hi - 0.5), -1, W - 1)
    count = np.maximum(c_hi - c_lo + 1, 0)
    has = np.flatnonzero(count)
    f, row, c_lo = f[has], row[has], c_lo[has]
    step = coef[6][f]
    depth = step * (c_lo + 0.5) + coef[7][f] * (row + 0.5) + coef[8][f]
    return _Spans(f, row * W + c_lo, count[has], depth, step)


def _chunks(counts: np.ndarray) -> list[slice]:
    """Consecutive slices of ``counts`` summing to about ``CHUNK`` each (at least one item)."""
    ends = np.cumsum(counts)
    out, start = [], 0
    while start < len(counts):
        before = int(ends[start - 1]) if start else 0
        stop = max(int(np.searchsorted(ends, before + CHUNK, "right")), start + 1)
        out.append(slice(start, stop))
        start = stop
    return out


def _cover_chunk(span: _Spans, part: slice, coef, W, zbuf, fbuf, bbuf) -> None:
    counts = span.count[part]
    start = np.cumsum(counts) - counts  # each pair's first candidate
    i = np.arange(int(counts.sum()))
    # per-pair values shifted by the pair's start, so one repeat and one add give each
    # candidate's pixel and depth (the fewest passes over the candidates)
    pid = np.repeat(span.first[part] - start, counts) + i
    f = np.repeat(span.face[part], counts)
    step = span.step[part]
    z = np.repeat(span.depth[part] - step * start, counts)
    if step.any():  # constant depth per triangle (the painter's order) skips this
        z += np.repeat(step, counts) * i
    # Unbuffered minimum per pixel, then the candidates that attain it and beat the earlier
    # chunks (lower ids) strictly; a tie inside the chunk goes to the lowest triangle id, so
    # that the face and its barycentrics come from one candidate.
    before = zbuf[pid]
    np.minimum.at(zbuf, pid, z)
    best = np.flatnonzero((z <= zbuf[pid]) & (z < before))
    pb, fb = pid[best], f[best]
    if _repeats(pb, len(zbuf)):
        tie = np.full(len(zbuf), np.iinfo(np.int64).max)
        np.minimum.at(tie, pb, fb)
        keep = fb == tie[pb]
        best, pb, fb = best[keep], pb[keep], fb[keep]
    fbuf[pb] = fb
    if bbuf is not None:
        yb, xb = np.divmod(pb, W)
        xb, yb = xb + 0.5, yb + 0.5
        l1 = coef[0][fb] * xb + coef[1][fb] * yb + coef[2][fb]
        l2 = coef[3][fb] * xb + coef[4][fb] * yb + coef[5][fb]
        bbuf[pb] = np.clip(np.column_stack([1.0 - l1 - l2, l1, l2]), 0.0, 1.0)


def _repeats(ids: np.ndarray, size: int) -> bool:
    """Whether ``ids`` (in ``range(size)``) holds a value twice. Scattering positions and
    reading them back finds it whichever duplicate the scatter kept."""
    slot = np.empty(size, dtype=np.int64)
    pos = np.arange(len(ids))
    slot[ids] = pos
    return bool((slot[ids] != pos).any())


def cover_lines(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray, width: int,
                height: int, line_width: int = 1) -> np.ndarray:
    """Flat ids of the pixels covered by segments (x0, y0)–(x1, y1) ``line_width`` pixels
    thick (see the module docstring); may repeat a pixel."""
    x0, y0, x1, y1 = (np.asarray(a, dtype=float).reshape(-1) for a in (x0, y0, x1, y1))
    if not (len(x0) == len(y0) == len(x1) == len(y1)):
        raise ValueError(f"cover_lines: x0, y0, x1, y1 hold {len(x0)}, {len(y0)}, {len(x1)} "
                         f"and {len(y1)} values; give one per segment to each")
    if line_width < 1:
        raise ValueError(f"cover_lines: line_width must be a whole number ≥ 1, not {line_width}")
    horiz = np.abs(x1 - x0) >= np.abs(y1 - y0)
    # swap to (major, minor) coordinates so both orientations share one stepping code
    ma0, ma1 = np.where(horiz, x0, y0), np.where(horiz, x1, y1)
    mi0, mi1 = np.where(horiz, y0, x0), np.where(horiz, y1, x1)
    lo, hi = np.minimum(ma0, ma1), np.maximum(ma0, ma1)
    s0, s1 = np.floor(lo).astype(np.int64), np.floor(hi).astype(np.int64)
    steps = s1 - s0 + 1
    seg = np.repeat(np.arange(len(x0)), steps)
    major = s0[seg] + np.arange(int(steps.sum())) - np.repeat(np.cumsum(steps) - steps, steps)
    span = ma1 - ma0
    t = np.where(span[seg] != 0, (major + 0.5 - ma0[seg]) / np.where(span == 0, 1, span)[seg],
                 0.0)
    m = mi0[seg] + np.clip(t, 0.0, 1.0) * (mi1 - mi0)[seg]
    first = np.ceil(m - 0.5 * line_width - 0.5).astype(np.int64)  # centre ≥ m − w/2
    minor = (first[:, None] + np.arange(line_width)).reshape(-1)
    major = np.repeat(major, line_width)
    h = np.repeat(horiz[seg], line_width)
    col, row = np.where(h, major, minor), np.where(h, minor, major)
    return _flat(col, row, width, height)


def cover_markers(x: np.ndarray, y: np.ndarray, radius: int, width: int, height: int,
                  *, round_: bool = False) -> np.ndarray:
    """Flat ids of the pixels of square (or round) markers centred at (x, y); may repeat."""
    x, y = np.asarray(x, dtype=float).reshape(-1), np.asarray(y, dtype=float).reshape(-1)
    if len(x) != len(y) or radius < 0:
        raise ValueError(f"cover_markers: {len(x)} x and {len(y)} y values with radius "
                         f"{radius}; give one y per x and a radius ≥ 0")
    d = np.arange(-radius, radius + 1)
    dc, dr = (a.reshape(-1) for a in np.meshgrid(d, d))
    if round_:
        inside = 2 * (dc * dc + dr * dr) <= radius * (2 * radius + 1)  # exact in integers
        dc, dr = dc[inside], dr[inside]
    col = (np.floor(x).astype(np.int64)[:, None] + dc).reshape(-1)
    row = (np.floor(y).astype(np.int64)[:, None] + dr).reshape(-1)
    return _flat(col, row, width, height)


def _flat(col: np.ndarray, row: np.ndarray, width: int, height: int) -> np.ndarray:
    ok = (col >= 0) & (col < width) & (row >= 0) & (row < height)
    return row[ok] * width + col[ok]
