"""Plan exports: the forms.npz contract, the stripe interpolant, the OBJ and the picture."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints.points import knoppel_angle, knoppel_angles
from planner.dec import d0, d1
from planner.export import KEYS, FormsFileError, PlanForms, read_forms, write_forms
from planner.export.obj import write_stripes_obj
from planner.export.render import render_stripes, write_stripes_png
from planner.export.stripes import face_texture, values_at
from planner.mesh.generate import cylinder
from planner.mesh.grid import planar_grid
from planner.mesh.record import build_mesh


def _forms(m) -> PlanForms:
    rng = np.random.default_rng(0)
    return PlanForms(m.vertices, m.faces, m.edges, rng.normal(size=m.n_edges),
                     rng.normal(size=m.n_edges), 0.5, 0.25, rng.uniform(size=m.n_vertices),
                     np.zeros(m.n_faces, dtype=np.int64), np.zeros(m.n_faces, dtype=np.int64))


def _disc(n: int = 7):
    return planar_grid(n, 0.2, 3)


def _angle_form(m, centre, P):
    th = np.arctan2(m.vertices[:, 1] - centre[1], m.vertices[:, 0] - centre[0])
    d = d0(m) @ th
    return P * ((d + np.pi) % (2 * np.pi) - np.pi) / (2 * np.pi)


def test_forms_round_trip_with_exactly_the_contract_keys(tmp_path):
    m = cylinder(5, 6)
    f = _forms(m)
    write_forms(tmp_path / "forms.npz", f)
    with np.load(tmp_path / "forms.npz") as data:
        assert sorted(data.files) == sorted(KEYS)
        assert data["period_course"].shape == () and data["k_course"].dtype.kind == "i"
    g = read_forms(tmp_path / "forms.npz")
    for k in KEYS:
        assert np.array_equal(np.asarray(getattr(g, k)), np.asarray(getattr(f, k)))


def test_bad_forms_files_are_named(tmp_path):
    m = cylinder(5, 6)
    f = _forms(m)
    arrays = {k: np.asarray(getattr(f, k)) for k in KEYS}
    del arrays["time"]
    np.savez(tmp_path / "a.npz", **arrays)
    with pytest.raises(FormsFileError, match="missing key.*time"):
        read_forms(tmp_path / "a.npz")
    arrays["time"] = np.zeros(3)
    np.savez(tmp_path / "b.npz", **arrays)
    with pytest.raises(FormsFileError, match=r"'time' has shape \(3,\)"):
        read_forms(tmp_path / "b.npz")
    arrays["time"] = np.zeros(m.n_vertices)
    arrays["period_wale"] = np.array([1.0, 2.0])
    np.savez(tmp_path / "c.npz", **arrays)
    with pytest.raises(FormsFileError, match="'period_wale' must be a scalar"):
        read_forms(tmp_path / "c.npz")
    (tmp_path / "d.npz").write_text("nonsense")
    with pytest.raises(FormsFileError, match="not a readable"):
        read_forms(tmp_path / "d.npz")


def test_vectorised_angle_on_rays_edges_and_barycentre():
    rng = np.random.default_rng(5)
    t = rng.random(200)
    z = np.zeros_like(t)
    edges = {0: np.c_[1 - t, t, z], 1: np.c_[z, 1 - t, t], 2: np.c_[t, z, 1 - t]}
    for m, b in edges.items():  # linear along each edge: (m + t) / 3
        assert np.allclose(knoppel_angles(b), (m + t) / 3, atol=1e-14)
    rim = np.concatenate(list(edges.values()))
    c = np.full(3, 1 / 3)
    rho = rng.uniform(0.05, 1.0, len(rim))[:, None]  # constant on rays from the barycentre
    assert np.allclose(knoppel_angles(c + rho * (rim - c)), knoppel_angles(rim), atol=1e-12)
    assert knoppel_angles(c[None])[0] == 0.0 and knoppel_angle(c) == 0.0


def test_closed_form_texture_is_the_integrated_function():
    m = _disc()
    f = 0.7 * m.vertices[:, 0] + 0.2 * m.vertices[:, 1] ** 2
    P = 0.45
    tex = face_texture(m, d0(m) @ f, P)
    rng = np.random.default_rng(1)
    faces = rng.integers(0, m.n_faces, 300)
    b = rng.dirichlet([1, 1, 1], size=300)
    want = np.einsum("ij,ij->i", b, f[m.faces[faces]])
    diff = values_at(tex, faces, b) - want
    diff -= diff[0]  # integration constant
    assert np.abs((diff + P / 2) % P - P / 2).max() < 1e-9


def test_singular_face_texture_is_continuous_across_every_edge():
    m = _disc()
    P = 0.3
    x = m.vertices[m.faces[17]]
    centre = x.mean(0) + 0.1 * (x[0] - x.mean(0))
    sigma = _angle_form(m, centre, P)
    k = np.rint(d1(m) @ sigma / P).astype(int)
    assert k[17] == 1 and np.count_nonzero(k) == 1
    tex = face_texture(m, sigma, P)
    for e in np.nonzero((m.edge_faces >= 0).all(axis=1))[0]:
        i, j = m.edges[e]
        vals = []
        for f in m.edge_faces[e]:
            corners = list(m.faces[f])
            b = np.zeros((3, 3))
            for row, t in enumerate((0.2, 0.5, 0.9)):
                b[row, corners.index(i)] = 1 - t
                b[row, corners.index(j)] = t
            vals.append(values_at(tex, np.full(3, f), b))
        d = vals[0] - vals[1]
        assert np.abs((d + P / 2) % P - P / 2).max() < 1e-9, f"edge {e}"


def _tube_textures():
    m = cylinder(12, 24, radius=1.0, height=2.0, jitter=0.2)
    course = face_texture(m, d0(m) @ m.vertices[:, 2], 0.4)
    wale = face_texture(m, _angle_form(m, (0, 0), 12 * 0.25), 0.25)  # 12 wales around
    return m, course, wale


def test_picture_shows_both_patterns_and_occludes():
    m, course, wale = _tube_textures()
    img = render_stripes(m, course, wale, size=120)
    assert img.shape == (240, 240, 3) and img.dtype == np.uint8
    assert (img[0, 0] == 255).all() and (img[-1, -1] == 255).all()
    left, right = img[:, :120].reshape(-1, 3).astype(int), img[:, 120:].reshape(-1, 3).astype(int)
    assert (left[:, 0] > left[:, 2] + 60).sum() > 500  # red course stripes
    assert (right[:, 2] > right[:, 0] + 60).sum() > 500  # blue wale stripes
    # z-buffer: a big square in front hides a small one behind it, whatever the face order
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    for front_first in (True, False):
        near = sq
        far = sq * [0.5, 0.5, 1] + [0.25, 0.25, -1.0]
        pts = np.r_[near, far] if front_first else np.r_[far, near]
        a, b = (0, 4) if front_first else (4, 0)
        faces = np.array([[a, a + 1, a + 2], [a, a + 2, a + 3], [b, b + 1, b + 2],
                          [b, b + 2, b + 3]])
        from planner.export.render import rasterise

        r = rasterise(build_mesh(pts, faces), 40, -90.0, 89.0)
        centre_face = r.face[20, 20]
        assert centre_face in (0, 1), "the near square must win at the centre"


def test_png_and_obj_files(tmp_path):
    from PIL import Image

    m, course, wale = _tube_textures()
    write_stripes_png(tmp_path / "stripes.png", m, course, wale, size=64)
    assert Image.open(tmp_path / "stripes.png").size == (128, 128)
    paths = write_stripes_obj(tmp_path / "stripes.obj", m, course, wale)
    assert [p.name for p in paths] == ["stripes.obj", "stripes.mtl", "stripes_texture.png"]
    text = (tmp_path / "stripes.obj").read_text()
    assert "mtllib stripes.mtl" in text and "usemtl stripes" in text
    assert text.count("\nv ") == m.n_vertices and text.count("\nvt ") == 3 * m.n_faces
    assert text.count("\nf ") == m.n_faces
    assert "map_Kd stripes_texture.png" in (tmp_path / "stripes.mtl").read_text()
    import trimesh

    back = trimesh.load(str(tmp_path / "stripes.obj"), process=False, force="mesh")
    assert len(back.faces) == m.n_faces


def test_closure_measures_a_loop_that_misses_a_period():
    m = cylinder(6, 12)
    P = 0.25
    closed = face_texture(m, _angle_form(m, (0, 0), 5 * P), P)
    assert closed.closure < 1e-9
    broken = face_texture(m, _angle_form(m, (0, 0), 5.3 * P), P)  # ∮ = 5.3 P
    assert broken.closure == pytest.approx(0.3, abs=1e-6)
