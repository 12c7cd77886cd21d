"""Mesh input: formats, merging, scale, and one specific error for each kind of bad file."""

from __future__ import annotations

import numpy as np
import pytest

from planner.errors import InputError
from planner.mesh import validate as mv
from planner.mesh.generate import cylinder
from planner.mesh.load import Triangles, load_mesh, merge_vertices, read_triangles


def _obj(tmp_path, text: str, name: str = "m.obj"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _write_obj(path, vertices, faces):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def test_every_mesh_error_is_an_input_error():
    for cls in (mv.MeshFormatError, mv.EmptyMeshError, mv.DegenerateGeometryError,
                mv.NonManifoldError, mv.OrientationError, mv.ComponentError,
                mv.NoBoundaryError, mv.TopologyError):
        assert issubclass(cls, mv.MeshError) and issubclass(cls, InputError)
        assert cls.exit_code == 3


@pytest.mark.parametrize("name, text, error, words", [
    ("empty.obj", "", mv.EmptyMeshError, "file is empty"),
    ("comments.obj", "# nothing here\n\n", mv.EmptyMeshError, "no faces"),
    ("points.obj", SQUARE, mv.EmptyMeshError, "no faces"),
    ("m.xyz", SQUARE, mv.MeshFormatError, "unsupported mesh format '.xyz'"),
    ("m.off", "hello world\n", mv.MeshFormatError, "cannot read as .off"),
    ("m.ply", "not a ply\x00\x01", mv.MeshFormatError, "cannot read as .ply"),
    ("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", mv.DegenerateGeometryError,
     "NaN or infinite coordinates at vertex 2"),
    ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
     mv.DegenerateGeometryError, "zero-area triangles .* at face 0"),
    ("twice.obj", SQUARE + "f 1 1 2\nf 1 2 3\n", mv.DegenerateGeometryError,
     "collapsed triangles .* at face 0"),
    ("merged.obj", SQUARE + "v 1 0 0\nf 1 2 3\nf 1 5 2\n", mv.DegenerateGeometryError,
     "collapsed triangles .* at face 1"),
    ("fin.obj", SQUARE + "v 0.5 0.5 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n", mv.NonManifoldError,
     r"not triangle-manifold: edge 0-1 \(3 faces\)"),
    ("bowtie.obj", SQUARE + "v 2 0 0\nv 2 1 0\nf 1 2 3\nf 2 5 6\n", mv.NonManifoldError,
     "fans of faces meet at vertex 1 "),
    ("flip.obj", SQUARE + "f 1 2 3\nf 1 3 4\nf 3 1 4\n", mv.NonManifoldError, "edge 0-2"),
    ("orient.obj", SQUARE + "f 1 2 3\nf 1 4 3\n", mv.OrientationError,
     "same way along edge 2-0 .faces 0, 1."),
    ("two.obj", SQUARE + "v 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 1 3 4\nf 5 6 7\n",
     mv.ComponentError, r"2 separate pieces \(2 faces, 1 faces\)"),
    ("tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n",
     mv.NoBoundaryError, "closed .*bunny-open-base"),
])
def test_bad_files_get_their_error(tmp_path, name, text, error, words):
    p = _obj(tmp_path, text, name)
    with pytest.raises(error, match=words) as info:
        load_mesh(p)
    assert str(p) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(mv.MeshFormatError, match="no such file"):
        load_mesh(tmp_path / "nope.obj")


def test_random_bytes_stl(tmp_path):
    p = tmp_path / "g.stl"
    p.write_bytes(bytes(range(256)) * 2)
    with pytest.raises((mv.MeshFormatError, mv.EmptyMeshError), match="g.stl"):
        load_mesh(p)


def test_a_handle_is_rejected(tmp_path):
    # a torus with one face removed: genus 1, one boundary loop
    n, m = 8, 6
    u, v = np.meshgrid(2 * np.pi * np.arange(n) / n, 2 * np.pi * np.arange(m) / m, indexing="ij")
    pts = np.column_stack([((3 + np.cos(v)) * np.cos(u)).ravel(),
                           ((3 + np.cos(v)) * np.sin(u)).ravel(), np.sin(v).ravel()])
    faces = []
    for i in range(n):
        for j in range(m):
            a, b = i * m + j, ((i + 1) % n) * m + j
            c, d = ((i + 1) % n) * m + (j + 1) % m, i * m + (j + 1) % m
            faces += [(a, b, c), (a, c, d)]
    p = _write_obj(tmp_path / "torus.obj", pts, faces[1:])
    with pytest.raises(mv.TopologyError, match="genus 1"):
        load_mesh(p)


def test_polygons_are_triangulated(tmp_path):
    p = _obj(tmp_path, SQUARE + "v 2 0.5 0\nf 1 2 3 4\nf 2 5 3\n")
    m = load_mesh(p)
    assert (m.n_vertices, m.n_faces) == (5, 3) and len(m.loops) == 1
    pent = _obj(tmp_path, "v 0 0 0\nv 1 0 0\nv 1.5 1 0\nv 0.5 1.6 0\nv -0.5 1 0\nf 1 2 3 4 5\n",
                "pent.obj")
    assert load_mesh(pent).n_faces == 3


def test_duplicate_vertices_are_merged_within_the_tolerance(tmp_path):
    # the square split along its diagonal with its own copies of the shared corners
    p = _obj(tmp_path, SQUARE + "v 1.0000000000001 1 0\nv 0 0 1e-13\nf 1 2 3\nf 6 5 4\n")
    tri = merge_vertices(read_triangles(p))
    assert tri.merged == 2 and tri.dropped == 0
    m = load_mesh(p)
    assert (m.n_vertices, m.n_faces, len(m.loops)) == (4, 2, 1)
    far = _obj(tmp_path, SQUARE + "v 1.001 1 0\nv 0 0 0.001\nf 1 2 3\nf 6 5 4\n", "far.obj")
    with pytest.raises(mv.ComponentError):
        load_mesh(far)  # 1e-3 is far beyond 1e-9 × diagonal: two pieces


def test_loose_vertices_are_dropped():
    square = np.array([[9, 9, 9], [0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    tri = merge_vertices(Triangles(square, np.array([[1, 2, 3], [1, 3, 4]])))
    assert tri.dropped == 1 and len(tri.vertices) == 4
    assert (tri.faces.min(), tri.faces.max()) == (0, 3)


def test_scale(tmp_path):
    c = cylinder(5, 8, radius=1.0, height=2.0)
    p = _write_obj(tmp_path / "c.obj", c.vertices, c.faces)
    a, b = load_mesh(p), load_mesh(p, scale=10.0)
    assert np.allclose(b.vertices, 10 * a.vertices)
    assert b.loops[0].length == pytest.approx(10 * a.loops[0].length)
    for bad in (0, -1.0, float("nan")):
        with pytest.raises(mv.MeshError, match="scale"):
            load_mesh(p, scale=bad)


@pytest.mark.parametrize("ext", ["ply", "stl", "off"])
def test_other_formats_round_trip(tmp_path, ext):
    import trimesh

    c = cylinder(6, 9, jitter=0.2)
    p = tmp_path / f"c.{ext}"
    trimesh.Trimesh(c.vertices, c.faces, process=False).export(str(p))
    m = load_mesh(p)  # STL stores three vertex copies per face: merging rejoins them
    assert (m.n_vertices, m.n_faces, len(m.loops)) == (c.n_vertices, c.n_faces, 2)
    assert sorted(lp.length for lp in m.loops) == pytest.approx(
        sorted(lp.length for lp in c.loops))
