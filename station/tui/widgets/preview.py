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

import numpy as np
from rich.text import Text
from textual.widgets import Static

from planner.forest import climb

STRIPE_STYLES = ["on #3465a4", "on #73d216", "on #cc0000", "on #edd400"]
ROW_STYLES = ["#729fcf", "#fcaf3e"]


def principal_xy(points: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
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
    """Integral of ``sigma`` along a BFS tree from vertex 0 (each other component from its
    lowest vertex; an isolated vertex gets 0)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    s = np.asarray(sigma, float).reshape(-1)
    n = int(n_vertices)
    if n == 0:
        return np.zeros(0)
    # signed edge ids +-(e+1) as entries: walking a -> b adds sigma[e], b -> a subtracts it
    # (mesh edges are unique, so no entry is the sum of two)
    ids = np.arange(1, len(e) + 1)
    graph = coo_matrix((np.r_[ids, -ids], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                       shape=(n, n)).tocsr()
    _, label = connected_components(graph, directed=False)
    up = np.zeros(n)  # phi[v] - phi[parent of v] along the tree (0 at a root)
    anc = np.arange(n)  # parent of v (a root is its own)
    roots = np.unique(label, return_index=True)[1]  # the lowest vertex of each component
    for root in roots.tolist():
        order, pred = breadth_first_order(graph, root, directed=True, return_predecessors=True)
        child = order[1:]
        if len(child):
            parent = pred[child]
            signed = np.asarray(graph[parent, child]).reshape(-1).astype(np.int64)
            up[child] = np.sign(signed) * s[np.abs(signed) - 1]
            anc[child] = parent
    # pointer doubling (planner.forest): log2(depth) array passes give every path sum (a
    # Python walk over 100k vertices took seconds)
    return climb(anc, up)[1]


def stripe_raster(vertices: np.ndarray, faces: np.ndarray, band: np.ndarray, width: int,
                  height: int) -> np.ndarray:
    """(height, width) int array: -1 empty, else the ``band`` value (per face) of the nearest
    face covering the cell centre."""
    xy, _depth = principal_xy(np.asarray(vertices, float), width, height)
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
    xy, depth = principal_xy(np.asarray(positions, float), width, height)
    out = np.full((height, width), -1, dtype=np.int64)
    node, row = _row_of_nodes(rows)
    if len(node) == 0:
        return out
    x, y = np.rint(xy[node, 0]).astype(np.int64), np.rint(xy[node, 1]).astype(np.int64)
    ok = (x >= 0) & (x < width) & (y >= 0) & (y < height)
    node, row, cell = node[ok], row[ok], y[ok] * width + x[ok]
    # nearest (largest depth) per cell; among equal depths the first in row order, as a
    # stitch-by-stitch drawing that only overwrites when strictly nearer leaves it
    pick = np.lexsort((np.arange(len(cell)), -depth[node], cell))
    first = pick[np.r_[True, cell[pick][1:] != cell[pick][:-1]]]
    out.reshape(-1)[cell[first]] = row[first]
    return out


def _row_of_nodes(rows: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    """The stitches of ``rows`` in row order and the row index of each."""
    sizes = np.array([len(r) for r in rows], dtype=np.int64)
    node = (np.concatenate([np.asarray(r, dtype=np.int64) for r in rows]) if sizes.sum()
            else np.zeros(0, dtype=np.int64))
    return node, np.repeat(np.arange(len(rows)), sizes)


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
        return principal_xy(points, width, height)[0]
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


def graph_upright(positions: np.ndarray, rows: list[list[int]], edges: np.ndarray,
                  wale_edges: np.ndarray, width: int, height: int
                  ) -> tuple[np.ndarray, list[int]]:
    """(height, width) raster (EMPTY, EDGE or a row index) of the knit graph drawn upright
    with its edges, and the rows ordered along the knitting direction (first = bottom)."""
    pos = np.asarray(positions, float)
    we = np.asarray(wale_edges).reshape(-1, 2)
    up = (pos[we[:, 1]] - pos[we[:, 0]]).sum(axis=0) if len(we) else np.zeros(3)
    xy = upright_xy(pos, up, width, height)
    from planner.export.raster import cover_lines

    out = np.full((height, width), EMPTY, dtype=np.int64)
    node, row = _row_of_nodes(rows)
    x, y = np.rint(xy[node, 0]).astype(np.int64), np.rint(xy[node, 1]).astype(np.int64)
    ok = (x >= 0) & (x < width) & (y >= 0) & (y < height)
    # a cell shared by stitches of several rows shows the last row (the highest index)
    np.maximum.at(out.reshape(-1), y[ok] * width + x[ok], row[ok])
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if len(e):  # edges only where no stitch is drawn (cell (x, y) = pixel centred x+1/2, y+1/2)
        flat = out.reshape(-1)
        on = cover_lines(xy[e[:, 0], 0] + 0.5, xy[e[:, 0], 1] + 0.5, xy[e[:, 1], 0] + 0.5,
                         xy[e[:, 1], 1] + 0.5, width, height)
        on = on[flat[on] == EMPTY]
        flat[on] = EDGE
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
    """Like ``stripe_raster`` but on given cell coordinates: cell (x, y) shows ``code`` of the
    nearest face (depth along the vertices' third principal axis, larger = nearer, one depth
    per face) whose triangle holds the point (x, y); -1 where none does."""
    from planner.export.raster import cover_triangles

    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0:
        return np.full((height, width), -1, dtype=np.int64)
    c = np.asarray(vertices, float) - np.mean(vertices, axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    depth = (c @ vt[-1])[f].mean(axis=1)
    # cell (x, y) is the raster's pixel whose centre is (x + 1/2, y + 1/2); least depth wins
    # there, so the depth is negated
    cover = cover_triangles(xy[f, 0] + 0.5, xy[f, 1] + 0.5, -depth, width, height)
    return np.where(cover.face >= 0, np.asarray(code)[np.maximum(cover.face, 0)], -1)
