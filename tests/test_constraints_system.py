"""Compiling constraints into A σ + C k = b: row structure, labels, and every bad input's error."""

from __future__ import annotations

import numpy as np
import pytest

from planner.constraints import (
    ConstraintError,
    ConstraintSet,
    FaceIndex,
    HelixElimination,
    LevelSet,
    PointPath,
    Polyline,
    StripeAlignment,
    StripePlacement,
    SurfacePoint,
    VertexPath,
    compile_system,
    load_constraints,
    parse_constraints,
    point_on_edge,
)
from planner.errors import InputError
from planner.mesh.generate import cylinder

AROUND = 10


@pytest.fixture(scope="module")
def mesh():
    return cylinder(12, AROUND)


def test_default_rows_course_and_wale(mesh):
    course = compile_system(mesh, ConstraintSet(), "course", 0.5)
    nb = len(mesh.boundary_edges)
    assert course.n_rows == mesh.n_faces + nb + 1  # faces, σ|∂M = 0, one boundary-tight path
    assert course.n_integers == 1 and "loop 0→1" in course.integer_labels[0]
    r = course.integer_rows[0]
    assert course.b[r] == pytest.approx(0.25) and course.C[r, 0] == pytest.approx(-0.5)
    path = course.A[r].toarray().ravel()
    assert np.count_nonzero(path) == 11  # 11 vertical edges from ring 0 to ring 11
    wale = compile_system(mesh, ConstraintSet(), "wale", 0.4)
    assert wale.n_rows == mesh.n_faces + 1 and wale.n_integers == 1
    assert wale.integer_labels == ("wale_closure: loop 0",)
    assert all(lab.startswith("face ") for lab in wale.row_labels[:mesh.n_faces])


def test_face_index_rows_and_free_integer(mesh):
    entries = (FaceIndex(5, 2, "course", "a"), FaceIndex(40, -2, "course", "b"),
               FaceIndex(60, None, "wale", "c"))
    course = compile_system(mesh, ConstraintSet(entries), "course", 0.5)
    assert course.b[5] == pytest.approx(1.0) and course.b[40] == pytest.approx(-1.0)
    assert list(course.singular_faces) == [5, 40]
    wale = compile_system(mesh, ConstraintSet(entries), "wale", 0.4)
    assert "face 60 index" in wale.integer_labels
    j = wale.integer_labels.index("face 60 index")
    assert wale.integer_rows[j] == 60 and wale.integer_faces[j] == 60
    fixed = wale.fix_integers({j: 3})
    assert fixed.n_integers == wale.n_integers - 1 and fixed.b[60] == pytest.approx(1.2)
    assert fixed.fixed == {"face 60 index": 3}


def _raises(mesh, entries, *words, form="course", **opts):
    with pytest.raises(ConstraintError) as err:
        compile_system(mesh, ConstraintSet(tuple(entries), **opts), form, 0.5)
    for w in words:
        assert w in str(err.value), str(err.value)
    assert isinstance(err.value, InputError)
    return str(err.value)


def test_bad_records_get_specific_errors(mesh):
    F, V = mesh.n_faces, mesh.n_vertices
    pair = (FaceIndex(30, 1, name="plus"), FaceIndex(70, -1, name="minus"))
    _raises(mesh, [FaceIndex(F, 1, name="fi")], "fi", f"unknown face {F}")
    _raises(mesh, [FaceIndex(3, 1, name="x"), FaceIndex(3, -1, name="y")], "y",
            "already has a stripe index (from x)")
    _raises(mesh, [FaceIndex(3, 1, name="x")], "sum to +1", "x (+1)")
    _raises(mesh, [LevelSet(VertexPath((0, V + 5)), name="ls")], "ls", f"unknown vertex {V + 5}")
    _raises(mesh, [LevelSet(VertexPath((7,)), name="ls")], "ls", "at least 2 vertices")
    _raises(mesh, [StripePlacement(SurfacePoint(3, (0.2, 0.2, 0.6)), from_loop=9, name="pl")],
            "pl", "unknown boundary loop 9")
    _raises(mesh, [], "root_loop", "unknown boundary loop 4", root_loop=4)
    _raises(mesh, [StripePlacement(SurfacePoint(3, (0.5, 0.2, 0.2)), name="pl")], "pl",
            "must be three numbers ≥ 0 that sum to 1")
    _raises(mesh, [*pair, StripePlacement(SurfacePoint(30, (1 / 3, 1 / 3, 1 / 3)), name="pl")],
            "pl", "barycentre of singular face 30")
    _raises(mesh, [*pair, LevelSet(PointPath(SurfacePoint(30, (0.2, 0.3, 0.5)),
                                             SurfacePoint(90, (0.2, 0.3, 0.5))), name="ls")],
            "ls", "inside singular face 30")
    a, b = point_on_edge(mesh, 30, 31, 0.5), point_on_edge(mesh, 31, 41, 0.5)
    # face 60 = (30, 31, 41): the segment a→b runs through it
    _raises(mesh, [FaceIndex(60, 1, name="s"), FaceIndex(90, -1, name="t"),
                   StripeAlignment(Polyline((a, b)), name="brush")], "brush",
            "segment 0 runs through singular face 60")
    far = point_on_edge(mesh, 80, 81, 0.5)
    _raises(mesh, [StripeAlignment(Polyline((a, far)), name="brush")], "brush",
            "points 0 and 1 do not lie in a common face")
    _raises(mesh, [StripeAlignment(Polyline((a,)), name="brush")], "at least 2 points")
    _raises(mesh, [StripePlacement(SurfacePoint(3, (0.2, 0.3, 0.5)), form="wale", name="pl")],
            "pl", "course form only", form="wale")
    _raises(mesh, [StripePlacement(point_on_edge(mesh, 2, 3, 0.5), name="on-rim")], "on-rim",
            "lies on boundary loop 0")
    _raises(mesh, [LevelSet(VertexPath((40, 40)), name="dot")], "dot", "zero length")
    _raises(mesh, [HelixElimination(VertexPath((40, 41)), name="he")], "he", "at least 3")


def test_singular_face_point_placement_is_allowed(mesh):
    pair = (FaceIndex(30, 1), FaceIndex(70, -1))
    system = compile_system(mesh, ConstraintSet((*pair, StripePlacement(
        SurfacePoint(30, (0.6, 0.3, 0.1)), name="pl"))), "course", 0.5)
    assert "pl" in system.integer_labels


EXAMPLE = """
[options]
root_loop = 0
boundary_tight = true

[[face_index]]
name = "short-row-a"
face = 30
index = 1

[[face_index]]
face = 70
index = -1

[[face_index]]
form = "wale"
face = 12
index = "free"

[[level_set]]
name = "join"
vertices = [40, 70]

[[level_set]]
from = {face = 22, bary = [0.2, 0.3, 0.5]}
to = {vertex = 95}
form = "wale"
value = 0.25

[[helix_elimination]]
form = "wale"
cycle = [50, 51, 52, 53, 54, 55, 56, 57, 58, 59]

[[placement]]
point = {face = 7, bary = [0.2, 0.3, 0.5]}

[[alignment]]
points = [{edge = [40, 41], t = 0.5}, {edge = [41, 51], t = 0.5}, {edge = [41, 52], t = 0.4}]
"""


def test_toml_example_round_trip(mesh, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(EXAMPLE)
    cset = load_constraints(f, mesh)
    assert len(cset.entries) == 8
    course = compile_system(mesh, cset, "course", 0.5)
    wale = compile_system(mesh, cset, "wale", 0.4)
    assert "face_index[0] 'short-row-a'" in course.row_labels[30]
    assert any(lab.startswith("level_set[0] 'join'") for lab in course.row_labels)
    assert any(lab.startswith("alignment[0]") for lab in course.row_labels)
    assert "placement[0]" in course.integer_labels
    assert any(lab.startswith("level_set[1]") for lab in wale.row_labels)
    assert any(lab.startswith("helix_elimination[0]") for lab in wale.row_labels)
    assert "face 12 index" in wale.integer_labels


@pytest.mark.parametrize("text, words", [
    ("[[level_set]]\nvalue = 1.0\n", ["level_set[0]", "give the path exactly one way"]),
    ("[[face_index]]\nface = 3\n", ["face_index[0]", "missing field(s) ['index']"]),
    ("[[face_index]]\nface = 3\nindex = 1.5\n", ["index must be an integer or \"free\""]),
    ("[[face_index]]\nface = 3\nindex = 1\ncolour = 2\n", ["unknown field(s) ['colour']"]),
    ("[[placement]]\npoint = {face = 3}\n", ["placement[0]", "point has keys ['face']"]),
    ("[[placement]]\npoint = {face = 3, bary = [1, 2]}\n", ["point.bary must be three"]),
    ("[[placement]]\npoint = {vertex = 9999}\n", ["unknown vertex 9999"]),
    ("[[alignment]]\npoints = [{edge = [0, 55], t = 0.5}, {vertex = 1}]\n",
     ["alignment[0]", "vertices 0 and 55 are not joined by an edge"]),
    ("[[alignment]]\npoints = [{edge = [0, 1], t = 1.5}]\n", ["t must be a number in [0, 1]"]),
    ("[[level_set]]\nform = \"weft\"\nvertices = [1, 2]\n", ["form must be"]),
    ("[[level_set]]\nfrom = {vertex = 1}\n", ["needs both from"]),
    ("[[helix]]\ncycle = [1, 2, 3]\n", ["unknown table(s) ['helix']"]),
    ("[options]\nroot = 1\n", ["[options] has unknown key 'root'"]),
    ("[options]\nboundary_tight = 1\n", ["boundary_tight must be bool"]),
    ("face_index = 3\n", ["face_index must be an array of tables"]),
    ("[[level_set]\n", ["not valid TOML"]),
])
def test_toml_errors_name_the_entry(mesh, tmp_path, text, words):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConstraintError) as err:
        load_constraints(f, mesh)
    msg = str(err.value)
    assert msg.startswith(str(f))
    for w in words:
        assert w in msg, msg


def test_missing_file_is_an_input_error(mesh, tmp_path):
    with pytest.raises(ConstraintError, match="cannot read the constraints file"):
        load_constraints(tmp_path / "none.toml", mesh)


def test_compile_errors_from_a_file_name_file_and_entry(mesh):
    cset = parse_constraints({"level_set": [{"name": "j", "vertices": [1, 10_000]}]}, mesh,
                             "my.toml")
    with pytest.raises(ConstraintError) as err:
        compile_system(mesh, cset, "course", 0.5)
    assert str(err.value).startswith("my.toml: level_set[0] 'j' (course): unknown vertex 10000")


def test_root_loop_given_only_when_the_file_sets_it(mesh):
    chosen = parse_constraints({"options": {"root_loop": 1}}, mesh)
    assert chosen.root_loop_given and chosen.rooted_at(0).root_loop == 1
    default = parse_constraints({"options": {"boundary_tight": True}}, mesh)
    assert not default.root_loop_given and default.rooted_at(1).root_loop == 1
    assert ConstraintSet().rooted_at(1).root_loop == 1
