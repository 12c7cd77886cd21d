"""Terminal previews of a plan: the course/wale stripes on the mesh and the knit graph's rows.

Projection: vertices are centred and projected on their two principal axes (largest spread
across the screen), the third axis is depth (nearer = larger); cells are twice as tall as wide,
so y is halved. Stripes: a vertex phase is the integral of the 1-form along a breadth-first
spanning tree from vertex 0 (``phi[head] = phi[tail] + sigma[e]`` for edge tail -> head); away
from singular faces it is defined modulo the period, which is all a stripe needs: band
``floor(2 phi / P) mod 2``. A cell shows the nearest face covering its centre, coloured by its
(course band, wale band) pair.

Upright views (``upright_xy``): the knitting direction (the time function's gradient for the
stripes, the mean wale edge for the knit graph) points up the screen, so the start is at the
bottom as the fabric leaves the machine; across is the widest direction left. The knit graph
is drawn with its edges (``·``), its cast-on row marked ``▲``, the last stitches of every wale
``■``, and, while the job knits, the row of the current course in reverse video. Each view has
a legend under it (``stripes_view``, ``graph_view``).
"""

from __future__ import annotations

from collections import deque

import numpy as np
from rich.text import Text
from textual.widgets import Static

STRIPE_STYLES = ["on #3465a4", "on #73d216", "on #cc0000", "on #edd400"]
ROW_STYLES = ["#729fcf", "#fcaf3e"]


def _project(points: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(n,2) cell coordinates and (n,) depth for (n,3) points (see the module docstring)."""
    c = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    axes = c @ vt.T
    xy = axes[:, :2].copy()
    xy[:, 1] *= -0.5  # screen y grows downwards; a cell is about twice as tall as wide
    span = np.ptp(xy, axis=0)
    span[span == 0] = 1.0
    scale = min((width - 1) / span[0], (height - 1) / span[1])
    xy = (xy - xy.min(axis=0)) * scale
    depth = axes[:, 2] if axes.shape[1] > 2 else np.zeros(len(points))
    return xy, depth


def vertex_phase(n_vertices: int, edges: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Integral of ``sigma`` along a BFS tree from vertex 0 (NaN where unreachable)."""
    adj: list[list[tuple[int, float]]] = [[] for _ in range(n_vertices)]
    for (a, b), s in zip(edges, sigma, strict=True):
        adj[a].append((b, s))
        adj[b].append((a, -s))
    phi = np.full(n_vertices, np.nan)
    for root in range(n_vertices):
        if not np.isnan(phi[root]):
            continue
        phi[root] = 0.0
        todo = deque([root])
        while todo:
            v = todo.popleft()
            for w, s in adj[v]:
                if np.isnan(phi[w]):
                    phi[w] = phi[v] + s
                    todo.append(w)
    return phi


def stripe_raster(vertices: np.ndarray, faces: np.ndarray, band: np.ndarray, width: int,
                  height: int) -> np.ndarray:
    """(height, width) int array: -1 empty, else the ``band`` value (per face) of the nearest
    face covering the cell centre."""
    xy, _depth = _project(np.asarray(vertices, float), width, height)
    return _raster_faces(xy, vertices, faces, band, width, height)


def stripe_bands(vertices, faces, edges, sigma_c, sigma_w, period_c, period_w) -> np.ndarray:
    """Per face: 2 * (course band) + (wale band), bands from the vertex phases."""
    n = len(vertices)
    faces = np.asarray(faces)
    bands = []
    for sigma, period in ((sigma_c, period_c), (sigma_w, period_w)):
        phi = vertex_phase(n, np.asarray(edges), np.asarray(sigma, float))
        bands.append(np.floor(2 * phi[faces].mean(axis=1) / period).astype(np.int64) % 2)
    return 2 * bands[0] + bands[1]


def graph_raster(positions: np.ndarray, rows: list[list[int]], width: int,
                 height: int) -> np.ndarray:
    """(height, width) int array: -1 empty, else the row index of the nearest stitch there."""
    xy, depth = _project(np.asarray(positions, float), width, height)
    out = np.full((height, width), -1, dtype=np.int64)
    zbuf = np.full((height, width), -np.inf)
    for r, row in enumerate(rows):
        for i in row:
            x, y = int(round(xy[i, 0])), int(round(xy[i, 1]))
            if 0 <= x < width and 0 <= y < height and depth[i] > zbuf[y, x]:
                zbuf[y, x] = depth[i]
                out[y, x] = r
    return out


def raster_text(raster: np.ndarray, *, stripes: bool) -> Text:
    text = Text()
    for line in raster:
        for value in line:
            if value < 0:
                text.append(" ")
            elif stripes:
                text.append(" ", style=STRIPE_STYLES[int(value) % 4])
            else:
                text.append("•", style=ROW_STYLES[int(value) % 2])
        text.append("\n")
    return text


class PlanPreview(Static):
    """Shows a raster from ``stripe_raster`` or ``graph_raster`` (or a message)."""

    DEFAULT_CSS = "PlanPreview { border: round $accent; height: 1fr; min-height: 8; }"

    def show_raster(self, title: str, raster: np.ndarray, *, stripes: bool) -> None:
        self.border_title = title
        self.update(raster_text(raster, stripes=stripes))

    def show_text(self, title: str, text: Text) -> None:
        self.border_title = title
        self.update(text)

    def show_message(self, title: str, message: str) -> None:
        self.border_title = title
        self.update(message)


# -- upright views with legends ---------------------------------------------------------------

START_STYLE, END_STYLE, EDGE_STYLE, CURRENT_STYLE = "bold #8ae234", "bold #ef2929", \
    "#555753", "reverse bold #fce94f"
EMPTY, EDGE = -1, -2


def upright_xy(points: np.ndarray, up: np.ndarray, width: int, height: int) -> np.ndarray:
    """(n,2) cell coordinates with ``up`` (a 3-vector) pointing up the screen; across is the
    widest spread perpendicular to it. Cells are about twice as tall as wide."""
    c = np.asarray(points, float) - np.mean(points, axis=0)
    u = np.asarray(up, float)
    norm = np.linalg.norm(u)
    if not np.isfinite(norm) or norm < 1e-12:  # no direction: the principal axes
        return _project(points, width, height)[0]
    u = u / norm
    rest = c - np.outer(c @ u, u)
    _, _, vt = np.linalg.svd(rest, full_matrices=False)
    across = vt[0]
    xy = np.column_stack([c @ across, -(c @ u) * 0.5])
    span = np.ptp(xy, axis=0)
    span[span == 0] = 1.0
    scale = min((width - 1) / span[0], (height - 1) / span[1])
    xy = (xy - xy.min(axis=0)) * scale
    xy[:, 0] += (width - 1 - xy[:, 0].max()) / 2  # centred across
    return xy


def time_direction(points: np.ndarray, time: np.ndarray) -> np.ndarray:
    """The least-squares direction along which ``time`` grows (the knitting direction)."""
    c = np.asarray(points, float) - np.mean(points, axis=0)
    t = np.asarray(time, float) - np.mean(time)
    return c.T @ t


def _line(out: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """Mark the cells from ``a`` to ``b`` as EDGE where nothing else is drawn yet."""
    h, w = out.shape
    steps = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
    for f in np.linspace(0.0, 1.0, steps + 1):
        x, y = (int(round(v)) for v in a + f * (b - a))
        if 0 <= x < w and 0 <= y < h and out[y, x] == EMPTY:
            out[y, x] = EDGE


def graph_upright(positions: np.ndarray, rows: list[list[int]], edges: np.ndarray,
                  wale_edges: np.ndarray, width: int, height: int
                  ) -> tuple[np.ndarray, list[int]]:
    """(height, width) raster (EMPTY, EDGE or a row index) of the knit graph drawn upright
    with its edges, and the rows ordered along the knitting direction (first = bottom)."""
    pos = np.asarray(positions, float)
    we = np.asarray(wale_edges).reshape(-1, 2)
    up = (pos[we[:, 1]] - pos[we[:, 0]]).sum(axis=0) if len(we) else np.zeros(3)
    xy = upright_xy(pos, up, width, height)
    out = np.full((height, width), EMPTY, dtype=np.int64)
    cells = np.rint(xy).astype(int)
    for r, row in enumerate(rows):
        for i in row:
            x, y = cells[i]
            if 0 <= x < width and 0 <= y < height:
                out[y, x] = r
    for a, b in np.asarray(edges).reshape(-1, 2):
        _line(out, xy[a], xy[b])
    level = [float(np.mean(xy[row, 1])) if len(row) else 0.0 for row in rows]
    order = sorted(range(len(rows)), key=lambda r: -level[r])  # bottom (largest y) first
    return out, order


def graph_view(graph, width: int, height: int, current_fraction: float | None = None) -> Text:
    """The knit graph upright with edges, start and end marks, and its legend. While knitting,
    ``current_fraction`` (course / courses) picks the row drawn highlighted: the rows in
    knitting order, each two machine courses (cast-on and bind-off make it approximate)."""
    rows = graph.rows()
    edges = np.concatenate([graph.course_edges().reshape(-1, 2),
                            graph.wale_edges().reshape(-1, 2)])
    raster, order = graph_upright(graph.positions, rows, edges, graph.wale_edges(), width,
                                  height)
    has_parent = np.zeros(graph.n, bool)
    has_child = np.zeros(graph.n, bool)
    we = graph.wale_edges().reshape(-1, 2)
    has_parent[we[:, 1]] = True
    has_child[we[:, 0]] = True
    first = order[0] if order else -1
    current = None
    if current_fraction is not None and order:
        current = order[min(len(order) - 1, int(current_fraction * len(order)))]
    # a row is "end" where its stitches have no wale child (the bind-off or an end vertex)
    ends = {r for r, row in enumerate(rows) if len(row) and not has_child[row].any()}
    text = Text()
    for line in raster:
        for value in line:
            v = int(value)
            if v == EMPTY:
                text.append(" ")
            elif v == EDGE:
                text.append("·", style=EDGE_STYLE)
            elif v == current:
                text.append("●", style=CURRENT_STYLE)
            elif v == first:
                text.append("▲", style=START_STYLE)
            elif v in ends:
                text.append("■", style=END_STYLE)
            else:
                text.append("•", style=ROW_STYLES[v % 2])
        text.append("\n")
    text.append("▲", style=START_STYLE)
    text.append(" start row  ")
    text.append("■", style=END_STYLE)
    text.append(" end  ")
    text.append("•", style=ROW_STYLES[0])
    text.append("•", style=ROW_STYLES[1])
    text.append(" rows  ")
    text.append("·", style=EDGE_STYLE)
    text.append(" edges  ↑ knitting\n")
    text.append(f"{len(rows)} rows, {graph.n} stitches")
    if current is not None:
        text.append("  ")
        text.append("●", style=CURRENT_STYLE)
        text.append(f" now: row {order.index(current) + 1} of {len(order)}")
    return text


def stripes_view(forms, width: int, height: int) -> Text:
    """The stripes upright (knitting direction up), the start loop's faces (least time)
    marked, and the legend."""
    v, f = forms["vertices"], forms["faces"]
    bands = stripe_bands(v, f, forms["edges"], forms["sigma_course"], forms["sigma_wale"],
                         float(forms["period_course"]), float(forms["period_wale"]))
    t = np.asarray(forms["time"], float)
    xy = upright_xy(v, time_direction(v, t), width, height)
    face_t = t[np.asarray(f)].mean(axis=1)
    span = float(np.ptp(face_t)) or 1.0
    code = np.where(face_t <= face_t.min() + 0.03 * span, 4,
                    np.where(face_t >= face_t.max() - 0.03 * span, 5, bands))
    raster = _raster_faces(xy, v, f, code, width, height)
    text = Text()
    for line in raster:
        for value in line:
            value = int(value)
            if value < 0:
                text.append(" ")
            elif value == 4:
                text.append("▲", style=START_STYLE)
            elif value == 5:
                text.append("■", style=END_STYLE)
            else:
                text.append(" ", style=STRIPE_STYLES[value % 4])
        text.append("\n")
    for i, name in enumerate(("course A wale A", "A/B", "B/A", "B/B")):
        text.append("  ", style=STRIPE_STYLES[i])
        text.append(f" {name}  " if i else f" {name}, ")
    text.append("\n")
    text.append("▲", style=START_STYLE)
    text.append(" start  ")
    text.append("■", style=END_STYLE)
    text.append(" end  ↑ knitting  ")
    text.append(f"P_c {float(forms['period_course']):g}, P_w {float(forms['period_wale']):g}")
    return text


def mesh_view(mesh, start: tuple[int, ...], end: tuple[int, ...], width: int,
              height: int) -> Text:
    """A job not planned yet: its mesh upright (from the start loops towards the rest), the
    faces on the start loops marked ``▲`` and those on the end loops ``■``."""
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    loops = {lp.id: lp.vertices for lp in mesh.loops}
    on_start = np.zeros(len(v), bool)
    on_end = np.zeros(len(v), bool)
    for i in start:
        on_start[loops.get(i, [])] = True
    for i in end:
        on_end[loops.get(i, [])] = True
    up = v.mean(axis=0) - (v[on_start].mean(axis=0) if on_start.any() else v.mean(axis=0))
    if on_end.any() and on_start.any():
        up = v[on_end].mean(axis=0) - v[on_start].mean(axis=0)
    xy = upright_xy(v, up, width, height)
    code = np.where(on_start[f].any(axis=1), 4, np.where(on_end[f].any(axis=1), 5, 0))
    raster = _raster_faces(xy, v, f, code, width, height)
    text = Text()
    for line in raster:
        for value in line:
            value = int(value)
            text.append(" " if value < 0 else "▲" if value == 4 else "■" if value == 5
                        else "░", style=START_STYLE if value == 4 else END_STYLE
                        if value == 5 else "")
        text.append("\n")
    text.append("▲", style=START_STYLE)
    text.append(" start loops  ")
    text.append("■", style=END_STYLE)
    text.append(f" end loops  ↑ knitting   {len(v)} vertices, {len(f)} faces (not planned yet)")
    return text


def _raster_faces(xy: np.ndarray, vertices, faces, code: np.ndarray, width: int,
                  height: int) -> np.ndarray:
    """Like ``stripe_raster`` but on given cell coordinates (depth: nearest to the viewer
    along the third axis)."""
    c = np.asarray(vertices, float) - np.mean(vertices, axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    depth = c @ vt[-1]
    out = np.full((height, width), -1, dtype=np.int64)
    zbuf = np.full((height, width), -np.inf)
    for fi, (i, j, k) in enumerate(np.asarray(faces)):
        p = xy[[i, j, k]]
        x0, y0 = np.floor(p.min(axis=0)).astype(int)
        x1, y1 = np.ceil(p.max(axis=0)).astype(int)
        d = float(depth[[i, j, k]].mean())
        m = np.array([[p[1, 0] - p[0, 0], p[2, 0] - p[0, 0]],
                      [p[1, 1] - p[0, 1], p[2, 1] - p[0, 1]]])
        det = np.linalg.det(m)
        for y in range(max(y0, 0), min(y1, height - 1) + 1):
            for x in range(max(x0, 0), min(x1, width - 1) + 1):
                if abs(det) < 1e-12:
                    inside = round(p[0, 0]) == x and round(p[0, 1]) == y
                else:
                    a, b = np.linalg.solve(m, np.array([x, y], float) - p[0])
                    inside = a >= -0.05 and b >= -0.05 and a + b <= 1.05
                if inside and d > zbuf[y, x]:
                    zbuf[y, x] = d
                    out[y, x] = code[fi]
    return out
