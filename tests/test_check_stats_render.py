"""Edge-length statistics and the knitgraph.png picture."""

from __future__ import annotations

import numpy as np
import pytest
from material import KNITGRAPHS
from PIL import Image

from planner.knitgraph import NONE, KnitGraph, read_knitgraph
from planner.knitgraph.render import COURSE, INCREASE, SHORT_END, WALE, write_knitgraph_png
from planner.knitgraph.stats import HIST_EDGES, edge_stats
from planner.mesh.generate import cylinder


def grid(per_row=10, rows=4, dx=0.2, dz=0.3, closed=True):
    """A tube graph with exact spacing: course chords dx apart (radius chosen), rows dz apart."""
    r = dx / (2 * np.sin(np.pi / per_row))
    n = per_row * rows
    t = 2 * np.pi * (np.arange(n) % per_row) / per_row
    pos = np.column_stack([r * np.cos(t), r * np.sin(t), dz * (np.arange(n) // per_row)])
    g = KnitGraph(pos, np.full(n, NONE), np.full(n, NONE), np.full((n, 2), NONE),
                  np.full((n, 2), NONE))
    for i in range(n):
        row, a = divmod(i, per_row)
        if closed or a + 1 < per_row:
            j = row * per_row + (a + 1) % per_row
            g.row_out[i], g.row_in[j] = j, i
        if row + 1 < rows:
            g.col_out[i, 0], g.col_in[i + per_row, 0] = i + per_row, i
    return g


def test_exact_spacing_is_all_within():
    st = edge_stats(grid(), period_c=0.3, period_w=0.2)
    assert st.course.count == 40 and st.wale.count == 30
    assert st.course.within == 1.0 and st.wale.within == 1.0 and st.within == 1.0
    assert st.course.mean == pytest.approx(0.2) and st.wale.mean == pytest.approx(0.3)
    i = int(np.searchsorted(HIST_EDGES, 1.0, side="right")) - 1
    assert st.course.histogram[i] == 40 and sum(st.course.histogram) == 40


def test_wrong_period_is_counted_outside():
    st = edge_stats(grid(), period_c=0.3, period_w=0.25)  # course edges are 20 % short
    assert st.course.within == 0.0 and st.wale.within == 1.0
    assert st.within == pytest.approx(30 / 70)
    d = st.to_dict()
    assert d["course"]["within_10pct"] == 0.0 and len(d["wale"]["histogram"]) == len(HIST_EDGES) - 1
    with pytest.raises(ValueError, match="positive"):
        edge_stats(grid(), 0.0, 0.2)


def test_shared_graph_statistics_are_plausible():
    g = read_knitgraph(KNITGRAPHS / "elbow.txt")
    ce = g.course_edges()
    lengths = np.linalg.norm(g.positions[ce[:, 1]] - g.positions[ce[:, 0]], axis=1)
    typical = float(np.median(lengths))
    st = edge_stats(g, period_c=typical, period_w=typical)
    assert 0.0 < st.course.within <= 1.0
    assert st.course.median == pytest.approx(typical)


def _colours(path):
    img = np.asarray(Image.open(path).convert("RGB")).reshape(-1, 3)
    return {tuple(c) for c in np.unique(img, axis=0)}


def test_render_draws_courses_wales_and_marks(tmp_path):
    g = grid(closed=False)  # open rows: short-row ends at both ends of each row
    g.col_out[0, 1] = 11  # make node 0 an increase (its second col_out)
    g.col_in[11, 1] = 0
    out = tmp_path / "knitgraph.png"
    write_knitgraph_png(g, out, size=200)
    cols = _colours(out)
    assert {COURSE, WALE, SHORT_END, INCREASE} <= cols
    assert Image.open(out).size == (400, 200)


def test_render_on_a_mesh(tmp_path):
    mesh = cylinder(rings=5, around=10, radius=0.32, height=0.9)
    g = grid()
    out = tmp_path / "knitgraph.png"
    write_knitgraph_png(g, out, mesh=mesh, node_faces=np.zeros(g.n, dtype=int), size=160)
    cols = _colours(out)
    assert COURSE in cols and SHORT_END not in cols  # closed rows have no ends
    assert any(c[0] == c[1] == c[2] and 150 < c[0] < 250 for c in cols)  # grey shaded faces


def test_given_lengths_replace_the_chords_and_must_match_the_edges():
    g = grid()
    ce, we = g.course_edges(), g.wale_edges()
    st = edge_stats(g, 0.3, 0.2, lengths=(np.full(len(ce), 0.2), np.full(len(we), 0.5)))
    assert st.course.within == 1.0 and st.wale.within == 0.0
    with pytest.raises(ValueError, match="course and .* wale values"):
        edge_stats(g, 0.3, 0.2, lengths=(np.zeros(1), np.zeros(len(we))))


def square_graph():
    """Two closed rows of two nodes (x ∈ {0, 1}, z ∈ {0, 1}, y = 0) joined by two wales: no
    short-row ends, increases or decreases, so only edges are drawn."""
    pos = np.array([[0.0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 1]])
    return KnitGraph(pos, row_in=[1, 0, 3, 2], row_out=[1, 0, 3, 2],
                     col_in=[[NONE, NONE], [NONE, NONE], [0, NONE], [1, NONE]],
                     col_out=[[2, NONE], [3, NONE], [NONE, NONE], [NONE, NONE]])


def _read(path):
    return np.asarray(Image.open(path).convert("RGB"))


def test_render_pixels_of_a_tiny_graph_are_where_its_edges_are(tmp_path):
    # size 105: scale 0.9·105 = 94.5 px per unit, centred: the nodes land on x ∈ {5.25, 99.75}
    # (left view; mirrored 204.75, 110.25 on the right) and y ∈ {99.75, 5.25} (z = 0, 1)
    out = tmp_path / "knitgraph.png"
    write_knitgraph_png(square_graph(), out, size=105)
    img = _read(out)
    assert img.shape == (105, 210, 3)
    expect = np.full(img.shape, 255, dtype=np.uint8)
    for c0, c1 in ((4, 6), (99, 101), (109, 111), (204, 206)):  # wales: 2 columns each
        expect[5:100, c0:c1] = WALE  # rows 5..99 (the pixels holding y from 5.25 to 99.75)
    for r0 in (4, 99):  # courses on top: rows whose centres lie within 1 px of y
        expect[r0:r0 + 2, 5:100] = COURSE  # columns 5..99, left view
        expect[r0:r0 + 2, 110:205] = COURSE
    assert (img == expect).all(), f"{(img != expect).any(axis=2).sum()} pixels differ"


def test_render_shades_the_mesh_and_hides_edges_on_its_far_side(tmp_path):
    from planner.mesh.record import build_mesh

    # a square sheet behind the graph's plane, its normal −y: it faces the left view only
    verts = np.array([[-0.1, 0.5, -0.1], [1.1, 0.5, -0.1], [1.1, 0.5, 1.1], [-0.1, 0.5, 1.1]])
    mesh = build_mesh(verts, np.array([[0, 1, 2], [0, 2, 3]]))
    out = tmp_path / "knitgraph.png"
    write_knitgraph_png(square_graph(), out, mesh=mesh, node_faces=np.zeros(4, int), size=105)
    img = _read(out)
    left, right = img[:, :105].reshape(-1, 3), img[:, 105:].reshape(-1, 3)
    grey = (240, 240, 240)  # 170 + 70·|n_y| with |n_y| = 1
    for half in (left, right):
        assert (half == grey).all(axis=1).sum() > 0.5 * 105 * 105  # the sheet fills the view
    assert (left == COURSE).all(axis=1).sum() > 300 and (left == WALE).all(axis=1).sum() > 300
    assert not (right == COURSE).all(axis=1).any() and not (right == WALE).all(axis=1).any()
    assert (img[52, 52] == grey).all() and (img[0, 0] == 255).all()


@pytest.mark.parametrize("which", ["tube", "elbow"])
def test_render_faces_agree_with_pillow_drawing_them_one_by_one(which):
    """Peer check of the shaded faces (left view) against Pillow's polygon fill in painter's
    order, as knitgraph.png was drawn before issue 16. Pillow also fills each polygon's
    outline, so it covers up to half a pixel more along every edge: the pictures may differ
    along edges, nowhere else."""
    from PIL import ImageDraw

    from planner.knitgraph.render import knitgraph_image
    from planner.mesh.generate import curved_cylinder
    from planner.mesh.record import build_mesh

    if which == "tube":  # elliptic and turned: its near and far walls differ in shade
        t = cylinder(12, 24, radius=1.0, height=3.0, jitter=0.3)
        c, s = np.cos(0.6), np.sin(0.6)
        turn = np.array([[2 * c, -2 * s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        mesh = build_mesh(t.vertices @ turn.T, t.faces)
    else:
        mesh = curved_cylinder()
    size = 200
    x = mesh.vertices[mesh.faces]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    hidden = int(np.argmax(n[:, 1]))  # one node on a face turned away: no marker, no edges
    g = KnitGraph(x[hidden].mean(axis=0)[None], [NONE], [NONE], [[NONE, NONE]],
                  [[NONE, NONE]])
    ours = knitgraph_image(g, mesh=mesh, node_faces=np.array([hidden]), size=size)[:, :size]
    pts = np.vstack([g.positions, mesh.vertices])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, scale = 0.5 * (lo + hi), 0.9 * size / max(hi[0] - lo[0], hi[2] - lo[2])
    img = Image.new("RGB", (size, size), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    for f in np.argsort(x[:, :, 1].mean(axis=1))[::-1]:  # far faces first
        q = np.column_stack([(x[f, :, 0] - centre[0]) * scale + size / 2,
                             -(x[f, :, 2] - centre[2]) * scale + size / 2])
        shade = int(170 + 70 * abs(n[f, 1]))
        draw.polygon([tuple(p) for p in q], fill=(shade, shade, shade))
    pillow = np.asarray(img)
    ours_on, pillow_on = (ours != 255).any(axis=2), (pillow != 255).any(axis=2)
    assert pillow_on.sum() > 0.4 * size * size  # the mesh fills the view
    assert (ours_on & ~pillow_on).sum() <= 0.005 * pillow_on.sum()  # not beyond Pillow's
    assert (pillow_on & ~ours_on).sum() <= 0.03 * pillow_on.sum()  # its outline, at most
    both = ours_on & pillow_on
    off = np.abs(ours.astype(int) - pillow.astype(int)).max(axis=2) > 10
    assert (off & both).sum() <= 0.04 * both.sum()
