"""The bulk rasteriser behind the plan pictures (``planner.export.raster``), against brute-force
per-pixel oracles of its stated conventions and against Pillow for the markers."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image, ImageDraw

import planner.export.raster as raster
from planner.export.raster import cover_lines, cover_markers, cover_triangles


def centres(width, height):
    """(row, col) grids and pixel-centre coordinates of a width × height image."""
    row, col = np.mgrid[0:height, 0:width]
    return row, col, col + 0.5, row + 0.5


def brute_force(x, y, depth, width, height):
    """Nearest triangle per pixel by a loop over pixels and triangles (the documented rule)."""
    face = np.full((height, width), -1)
    best = np.full((height, width), np.inf)
    row, col, px, py = centres(width, height)
    for f in range(len(x)):
        a = np.array([[x[f, 1] - x[f, 0], x[f, 2] - x[f, 0]],
                      [y[f, 1] - y[f, 0], y[f, 2] - y[f, 0]]])
        if abs(np.linalg.det(a)) < 1e-12:
            continue
        l12 = np.linalg.solve(a, np.stack([px.ravel() - x[f, 0], py.ravel() - y[f, 0]]))
        lam = np.vstack([1 - l12.sum(axis=0), l12])
        inside = (lam >= -raster.EDGE_EPS).all(axis=0).reshape(height, width)
        z = (depth[f] @ lam).reshape(height, width)
        win = inside & (z < best)
        face[win], best[win] = f, z[win]
    return face


def test_two_triangles_tile_a_rectangle_without_gaps_or_overlap():
    # rectangle [2.3, 17.6] × [1.2, 9.9] split along its diagonal
    x = np.array([[2.3, 17.6, 17.6], [2.3, 17.6, 2.3]])
    y = np.array([[1.2, 1.2, 9.9], [1.2, 9.9, 9.9]])
    cov = cover_triangles(x, y, np.zeros(2), 20, 12, bary=True)
    row, col, px, py = centres(20, 12)
    expect = (px >= 2.3) & (px <= 17.6) & (py >= 1.2) & (py <= 9.9)
    assert ((cov.face >= 0) == expect).all()
    assert expect.sum() == 16 * 9  # columns 2..17, rows 1..9
    # barycentrics reproduce the pixel centre and sum to one
    hit = cov.face >= 0
    f, lam = cov.face[hit], cov.bary[hit]
    assert np.allclose(lam.sum(axis=1), 1.0)
    assert np.allclose(np.einsum("ij,ij->i", lam, x[f]), px[hit])
    assert np.allclose(np.einsum("ij,ij->i", lam, y[f]), py[hit])


@pytest.mark.parametrize("chunk", [raster.CHUNK, 37])
def test_nearest_triangle_matches_brute_force(monkeypatch, chunk):
    monkeypatch.setattr(raster, "CHUNK", chunk)  # small chunks: ties across passes
    rng = np.random.default_rng(7)
    W, H, F = 31, 23, 80
    centre = rng.uniform([-3, -3], [W + 3, H + 3], size=(F, 1, 2))
    corners = centre + rng.normal(0.0, 5.0, size=(F, 3, 2))
    x, y = corners[..., 0], corners[..., 1]
    depth = rng.uniform(0, 10, size=(F, 3))
    cov = cover_triangles(x, y, depth, W, H)
    assert cov.bary is None
    oracle = brute_force(x, y, depth, W, H)
    assert (oracle >= 0).sum() > 300  # the test has something to compare
    assert (brute_force(x, y, -depth, W, H) != oracle).sum() > 50  # and depth decides it
    assert (cov.face == oracle).all()


def test_constant_depth_is_the_painters_order_and_ties_go_to_the_lower_id():
    big = [[0.0, 30.0, 0.0], [0.0, 0.0, 30.0]]
    x = np.array([big[0], big[0], big[0]])
    y = np.array([big[1], big[1], big[1]])
    assert (cover_triangles(x, y, np.array([3.0, 1.0, 2.0]), 8, 8).face[:5, :5] == 1).all()
    assert (cover_triangles(x, y, np.array([2.0, 2.0, 2.0]), 8, 8).face[:5, :5] == 0).all()


def test_degenerate_and_outside_triangles_cover_nothing():
    x = np.array([[1.0, 5.0, 9.0], [-50.0, -40.0, -45.0]])
    y = np.array([[1.0, 5.0, 9.0], [2.0, 2.0, 8.0]])  # a line; left of the image
    assert (cover_triangles(x, y, np.zeros(2), 10, 10).face == -1).all()
    with pytest.raises(ValueError, match="one row per triangle"):
        cover_triangles(x, y, np.zeros(3), 10, 10)


def mask(ids, width, height):
    m = np.zeros(width * height, dtype=bool)
    m[ids] = True
    return m.reshape(height, width)


def test_lines_horizontal_and_vertical_are_exactly_their_band():
    m = mask(cover_lines([2.25], [5.3], [9.75], [5.3], 12, 10, 2), 12, 10)
    expect = np.zeros((10, 12), dtype=bool)
    expect[4:6, 2:10] = True  # rows whose centres lie in [4.3, 6.3); columns 2..9
    assert (m == expect).all()
    m = mask(cover_lines([7.6], [8.2], [7.6], [1.1], 12, 10, 3), 12, 10)
    expect = np.zeros((10, 12), dtype=bool)
    expect[1:9, 6:9] = True  # columns whose centres lie in [6.1, 9.1); rows 1..8
    assert (m == expect).all()


def test_sloped_lines_match_a_per_column_oracle():
    rng = np.random.default_rng(3)
    W, H = 40, 30
    for _ in range(25):
        (x0, y0), (x1, y1) = rng.uniform(1, [W - 1, H - 1], size=(2, 2))
        width = int(rng.integers(1, 4))
        got = mask(cover_lines([x0], [y0], [x1], [y1], W, H, width), W, H)
        expect = np.zeros((H, W), dtype=bool)
        horiz = abs(x1 - x0) >= abs(y1 - y0)
        a0, a1, b0, b1 = (x0, x1, y0, y1) if horiz else (y0, y1, x0, x1)
        for s in range(int(np.floor(min(a0, a1))), int(np.floor(max(a0, a1))) + 1):
            t = min(max((s + 0.5 - a0) / (a1 - a0), 0.0), 1.0)
            m = b0 + t * (b1 - b0)
            for k in range(-5, H + 5):
                if m - width / 2 <= k + 0.5 < m + width / 2 and 0 <= k < (H if horiz else W):
                    expect[(k, s) if horiz else (s, k)] = True
        assert (got == expect).all()
        # exactly ``width`` pixels across every step of the major axis
        counts = got.sum(axis=0 if horiz else 1)
        assert set(counts[counts > 0]) == {width}


def test_a_segment_shorter_than_a_pixel_marks_its_pixel():
    m = mask(cover_lines([4.2], [3.7], [4.4], [3.8], 8, 8), 8, 8)
    assert m.sum() == 1 and m[3, 4]
    assert len(cover_lines([-5.0], [-5.0], [-1.0], [-2.0], 8, 8, 2)) == 0  # clipped away
    with pytest.raises(ValueError, match="line_width"):
        cover_lines([0.0], [0.0], [1.0], [1.0], 8, 8, 0)
    with pytest.raises(ValueError, match="one per segment"):
        cover_lines([0.0, 1.0], [0.0], [1.0], [1.0], 8, 8)
    with pytest.raises(ValueError, match="one y per x"):
        cover_markers([1.0, 2.0], [1.0], 4, 8, 8)


@pytest.mark.parametrize("radius", [1, 2, 3, 4])
def test_markers_are_pillows_rectangle_and_ellipse(radius):
    for x, y in ((20.0, 20.0), (20.3, 20.7), (20.9, 20.1), (17.5, 22.5)):
        box = [x - radius, y - radius, x + radius, y + radius]
        for round_, shape in ((False, "rectangle"), (True, "ellipse")):
            img = Image.new("L", (40, 40), 0)
            getattr(ImageDraw.Draw(img), shape)(box, fill=255)
            pillow = np.asarray(img) > 0
            ours = mask(cover_markers([x], [y], radius, 40, 40, round_=round_), 40, 40)
            assert (ours == pillow).all(), (shape, radius, x, y)
