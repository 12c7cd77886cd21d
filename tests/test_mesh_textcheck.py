"""``first_bad_line`` names the damaged line of an OBJ, OFF, ASCII STL or PLY header, so an
unreadable mesh is reported as ``path:line: what`` instead of the library's words; valid files
have none."""

from __future__ import annotations

import pytest
from material import MESHES

from planner.mesh.load import load_mesh
from planner.mesh.textcheck import first_bad_line
from planner.mesh.validate import MeshFormatError

OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\nf 1 2 3\nf 2/1/1 4//1 3\n"
OFF = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n"
PLY = ("ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
       "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
       "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
STL = ("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
       "endloop\nendfacet\nendsolid t\n")
VALID = {"obj": OBJ, "off": OFF, "ply": PLY, "stl": STL}


@pytest.mark.parametrize("path", sorted(MESHES.glob("*.obj")))
def test_the_material_has_no_bad_line(path):
    assert first_bad_line(path.read_bytes(), "obj") is None


def test_small_valid_files_have_no_bad_line():
    for fmt, text in VALID.items():
        assert first_bad_line(text.encode(), fmt) is None, fmt
    assert first_bad_line(b"\xff\x00binary", "stl") is None  # binary formats: not judged


@pytest.mark.parametrize("fmt, old, new, line, problem", [
    ("obj", "v 1 0 0", "v 1 0", 2, "'v' needs 3, 4, 6 or 7 numbers, got '1 0'"),
    ("obj", "v 1 0 0", "v 1 x 0", 2, "'v' needs 3, 4, 6 or 7 numbers, got '1 x 0'"),
    ("obj", "vn 0 0 1", "vn 0 1", 6, "'vn' needs 3 numbers"),
    ("obj", "f 1 2 3", "f 1 2", 7, "a face needs at least 3 corners, got 2"),
    ("obj", "f 1 2 3", "f 1 2 9", 7, "face uses vertex 9, but the file has vertices 1..4"),
    ("obj", "f 1 2 3", "f 1 2 -9", 7, "face uses vertex -4, but the file has vertices 1..4"),
    ("obj", "f 1 2 3", "f 0 2 3", 7, "face corner 0: OBJ vertex numbers start at 1"),
    ("obj", "f 1 2 3", "f 1 two 3", 7, "face corner 'two' is not a vertex number"),
    ("obj", "v 0 1 0", "v 0 1 0 # \xe9", 3, "not UTF-8 text (byte 26)"),
    ("off", "OFF\n", "FOO\n", 1, "starts with the keyword OFF"),
    ("off", "4 2 0", "4 x 0", 2, "the count line must be 'V F E' integers"),
    ("off", "4 2 0", "9 2 0", 2, "announces 9 vertices and 2 faces, the file holds 6 lines"),
    ("off", "1 0 0\n", "1 0\n", 4, "a vertex line needs 3 numbers, got '1 0'"),
    ("off", "3 0 1 2", "3 0 1", 7, "needs n ≥ 3 and n ids, got [3, 0, 1]"),
    ("off", "3 0 1 2", "3 0 1 7", 7, "face uses vertex 7, but the file has vertices 0..3"),
    ("off", "3 0 1 2", "3 0 1.5 2", 7, "a face line needs integers"),
    ("ply", "ply\n", "plx\n", 1, "starts with the line 'ply'"),
    ("ply", "format ascii 1.0", "format asci 1.0", 2, "format must be one of ascii"),
    ("ply", "element vertex 3", "element vertex three", 4, "'element NAME COUNT'"),
    ("ply", "property float y", "property flaot y", 6, "'property TYPE NAME'"),
    ("ply", "property float y", "proprety float y", 6, "unknown PLY header keyword 'proprety'"),
    ("ply", "end_header", "end_headr", 1, "no 'end_header' line"),
    ("stl", "vertex 1 0 0", "vertex 1 0", 5, "a vertex line needs 3 numbers, got 'vertex 1 0'"),
    ("stl", "normal 0 0 1", "normal 0 x 1", 2, "a facet normal needs 3 numbers"),
])
def test_damage_is_named_by_line(fmt, old, new, line, problem):
    text = VALID[fmt].replace(old, new, 1)
    assert text != VALID[fmt]
    data = text.encode("latin-1") if "\xe9" in new else text.encode()
    found = first_bad_line(data, fmt)
    assert found is not None and found[0] == line and problem in found[1]


def test_load_mesh_names_the_line_trimesh_could_not_read(tmp_path):
    p = tmp_path / "m.off"
    p.write_text(OFF.replace("3 0 1 2", "3 0 1.5 2", 1))
    with pytest.raises(MeshFormatError) as err:
        load_mesh(p)
    assert str(err.value).startswith(f"{p}:7: cannot read as .off: a face line needs integers")


PLY = ("ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
       "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
       "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
STL = ("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
       "endloop\nendfacet\nendsolid t\n")


