"""Previews that explain: the knit graph drawn upright (knitting direction up the screen, the
cast-on row at the bottom, the ends at the top), with its edges, a legend and the row and
stitch counts; the row of the current course highlighted; the stripes upright with the start
marked at the bottom. Checked on an analytic tube whose rows are stacked along x (so the old
principal-axis projection would have laid it on its side)."""

from __future__ import annotations

import numpy as np

from planner.knitgraph import NONE, KnitGraph
from station.tui.widgets.preview import graph_view, stripes_view, upright_xy

ROWS, PER_ROW, RADIUS, PITCH = 12, 16, 5.0, 2.0


def tube_graph() -> KnitGraph:
    """Rows of PER_ROW stitches round a tube along +x, each stitch wale-linked to the one
    above; the tube is longer (24) than wide (10)."""
    n = ROWS * PER_ROW
    pos = np.zeros((n, 3))
    row_in, row_out = np.full(n, NONE), np.full(n, NONE)
    col_in, col_out = np.full((n, 2), NONE), np.full((n, 2), NONE)
    for r in range(ROWS):
        for k in range(PER_ROW):
            a = 2 * np.pi * k / PER_ROW
            i = r * PER_ROW + k
            pos[i] = (r * PITCH, RADIUS * np.cos(a), RADIUS * np.sin(a))
            nxt = r * PER_ROW + (k + 1) % PER_ROW
            row_out[i], row_in[nxt] = nxt, i
            if r + 1 < ROWS:
                col_out[i, 0], col_in[i + PER_ROW, 0] = i + PER_ROW, i
    return KnitGraph(pos, row_in, row_out, col_in, col_out)


def marks_by_line(text) -> list[str]:
    return str(text).splitlines()


def test_upright_puts_the_direction_up_the_screen():
    pts = np.array([[0, 0, 0], [10, 0, 0], [0, 3, 0], [10, 3, 0]], float)
    xy = upright_xy(pts, np.array([1.0, 0, 0]), 40, 20)
    assert xy[1, 1] < xy[0, 1] and xy[3, 1] < xy[2, 1]  # larger x is higher (smaller y)


def test_knit_graph_is_upright_with_edges_marks_and_legend():
    g = tube_graph()
    lines = marks_by_line(graph_view(g, 40, 14))
    raster, legend = lines[:14], lines[14:]
    starts = [y for y, line in enumerate(raster) if "▲" in line]
    ends = [y for y, line in enumerate(raster) if "■" in line]
    assert starts and ends and min(starts) > max(ends)  # cast-on below, ends on top
    assert max(starts) == max(y for y, line in enumerate(raster) if line.strip())
    assert any("·" in line for line in raster)  # edges drawn between stitches
    text = "\n".join(legend)
    assert "▲ start row" in text and "■ end" in text and "↑ knitting" in text
    assert f"{ROWS} rows, {ROWS * PER_ROW} stitches" in text


def test_the_current_course_row_is_highlighted():
    g = tube_graph()
    text = graph_view(g, 40, 14, current_fraction=0.5)
    assert "● now: row 7 of 12" in str(text)
    highlighted = [span for span in text.spans if "reverse" in str(span.style)]
    assert highlighted  # drawn in reverse video
    lines = str(text).splitlines()[:14]
    rows_with = [y for y, line in enumerate(lines) if "●" in line]
    assert rows_with and all(3 <= y <= 10 for y in rows_with)  # in the middle, not an end


def test_stripes_are_upright_with_the_start_at_the_bottom():
    # a cylinder along +z: time grows with z; course and wale forms of unit period
    n, m = 8, 12
    verts, faces = [], []
    for j in range(m):
        for i in range(n):
            a = 2 * np.pi * i / n
            verts.append((np.cos(a) * 3, np.sin(a) * 3, j * 2.0))
    for j in range(m - 1):
        for i in range(n):
            a, b = j * n + i, j * n + (i + 1) % n
            faces += [(a, b, b + n), (a, b + n, a + n)]
    verts, faces = np.array(verts), np.array(faces)
    edges = np.array(sorted({tuple(sorted(e)) for f in faces for e in
                             ((f[0], f[1]), (f[1], f[2]), (f[0], f[2]))}))
    forms = {"vertices": verts, "faces": faces, "edges": edges,
             "sigma_course": verts[edges[:, 1], 2] - verts[edges[:, 0], 2],
             "sigma_wale": np.zeros(len(edges)), "period_course": 4.0, "period_wale": 4.0,
             "time": verts[:, 2]}
    lines = str(stripes_view(forms, 30, 12)).splitlines()
    raster = lines[:12]
    starts = [y for y, line in enumerate(raster) if "▲" in line]
    ends = [y for y, line in enumerate(raster) if "■" in line]
    assert starts and ends and min(starts) > max(ends)
    assert "▲ start" in lines[-1] and "↑ knitting" in lines[-1]


def test_a_job_not_planned_yet_shows_its_mesh_upright_from_start_to_end_loops():
    from planner.mesh.load import load_mesh
    from station.data import DEMO_MESH
    from station.tui.widgets.preview import mesh_view

    for start, end in (((0,), (1,)), ((1,), (0,))):  # upright whichever end knitting starts
        lines = str(mesh_view(load_mesh(DEMO_MESH), start, end, 40, 14)).splitlines()
        raster = lines[:14]
        starts = [y for y, line in enumerate(raster) if "▲" in line]
        ends = [y for y, line in enumerate(raster) if "■" in line]
        assert starts and ends and min(starts) > max(ends), (start, raster)
        assert "not planned yet" in lines[-1]


# -- the bulk drawing against a cell-by-cell oracle ---------------------------------------------

def brute_face_cells(xy, vertices, faces, code, width, height):
    """Per cell, every face tried: the nearest (largest depth along the third principal axis)
    whose triangle holds the cell's point (barycentrics >= -1e-9, the raster's edge rule)."""
    c = np.asarray(vertices, float) - np.mean(vertices, axis=0)
    depth = (c @ np.linalg.svd(c, full_matrices=False)[2][-1])[faces].mean(axis=1)
    out = np.full((height, width), -1)
    best = np.full((height, width), -np.inf)
    for fi, tri in enumerate(faces):
        p = xy[tri]
        m = np.array([p[1] - p[0], p[2] - p[0]]).T
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        for y in range(height):
            for x in range(width):
                a, b = np.linalg.solve(m, np.array([x, y], float) - p[0])
                if min(a, b, 1 - a - b) >= -1e-9 and depth[fi] > best[y, x]:
                    best[y, x], out[y, x] = depth[fi], code[fi]
    return out


def test_face_cells_match_a_cell_by_cell_drawing_on_the_demo_sleeve():
    from planner.mesh.load import load_mesh
    from station.demo import DEMO_MESH
    from station.tui.widgets.preview import principal_xy, stripe_raster

    mesh = load_mesh(DEMO_MESH)
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    code = np.arange(len(f)) % 7
    xy, _ = principal_xy(v, 24, 10)
    assert np.array_equal(stripe_raster(v, f, code, 24, 10),
                          brute_face_cells(xy, v, f, code, 24, 10))


def test_knit_graph_cells_match_a_stitch_by_stitch_drawing():
    from station.tui.widgets.preview import EDGE, EMPTY, graph_upright

    g = tube_graph()
    rows = g.rows()
    edges = np.concatenate([g.course_edges().reshape(-1, 2), g.wale_edges().reshape(-1, 2)])
    got, _ = graph_upright(g.positions, rows, edges, g.wale_edges(), 40, 14)
    we = g.wale_edges().reshape(-1, 2)
    xy = upright_xy(g.positions, (g.positions[we[:, 1]] - g.positions[we[:, 0]]).sum(0), 40, 14)
    want = np.full((14, 40), EMPTY)
    for r, row in enumerate(rows):  # stitches: a later row drawn over an earlier one
        for i in row:
            x, y = np.rint(xy[i]).astype(int)
            if 0 <= x < 40 and 0 <= y < 14:
                want[y, x] = r
    stitches = want >= 0
    assert np.array_equal(got[stitches], want[stitches])
    # edges: an edge cell lies on a segment (its centre within one cell of it), and every
    # segment is drawn without gaps: each cell column (row, for a steep one) it crosses has a
    # drawn cell (edge or stitch) next to it
    drawn = got != EMPTY
    seg_a, seg_b = xy[edges[:, 0]], xy[edges[:, 1]]

    def distance(p):
        d = seg_b - seg_a
        t = np.clip(((p - seg_a) * d).sum(1) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
        return np.linalg.norm(seg_a + t[:, None] * d - p, axis=1)

    for y, x in zip(*np.nonzero(got == EDGE), strict=True):
        assert distance(np.array([x, y], float)).min() <= 1.0, (x, y)
    for a, b in zip(seg_a, seg_b, strict=True):
        major = 0 if abs(b[0] - a[0]) >= abs(b[1] - a[1]) else 1
        lo, hi = sorted((a[major], b[major]))
        for m in range(int(np.ceil(lo)), int(np.floor(hi)) + 1):
            t = (m - a[major]) / (b[major] - a[major]) if b[major] != a[major] else 0.0
            c = np.rint(a + t * (b - a)).astype(int)
            near = [(c[0] + dx, c[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)]
            assert any(0 <= x < 40 and 0 <= y < 14 and drawn[y, x] for x, y in near
                       ) or not (0 <= c[0] < 40 and 0 <= c[1] < 14), (a, b, m)
    assert set(np.unique(got[~stitches])) <= {EMPTY, EDGE}
