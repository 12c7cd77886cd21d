"""The plan pipeline end to end: outputs, the forms.npz contract, automatic constraints, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.dec import d1
from planner.errors import InputError
from planner.export import KEYS
from planner.mesh.generate import cap, cylinder
from planner.pipeline import PlanParams, plan_mesh
from planner.timefunction import TimeFunctionError
from station.cli import main


def _write_obj(path, mesh):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def tube(tmp_path_factory):
    """A small jittered tube (radius 10 mm, height 30 mm) planned once through the CLI."""
    d = tmp_path_factory.mktemp("plan")
    mesh = cylinder(14, 16, radius=10.0, height=30.0, jitter=0.3, seed=2)
    obj = _write_obj(d / "tube.obj", mesh)
    return d, obj, mesh


@pytest.fixture(scope="module")
def planned(tube):
    d, obj, mesh = tube
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "2.5",
                     "--wale-width", "3", "--out", str(d / "out")])
    return code, d / "out", err.getvalue(), mesh


def test_cli_plan_writes_every_output(planned):
    code, out, err, _ = planned
    assert code == 0, err
    for name in ("forms.npz", "report.json", "stripes.obj", "stripes.mtl", "stripes_texture.png",
                 "stripes.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for stage in ("load", "time", "guidance", "constraints", "solve course", "solve wale",
                  "export"):
        assert f"{stage}" in err and "done in" in err


def test_forms_npz_has_exactly_the_contract(planned):
    _, out, _, mesh = planned
    with np.load(out / "forms.npz") as f:
        assert sorted(f.files) == sorted(KEYS)
        V, F, E = mesh.n_vertices, mesh.n_faces, mesh.n_edges
        assert f["vertices"].shape == (V, 3) and f["faces"].shape == (F, 3)
        assert f["edges"].shape == (E, 2) and (f["edges"][:, 0] < f["edges"][:, 1]).all()
        assert f["sigma_course"].shape == (E,) and f["sigma_wale"].shape == (E,)
        assert f["time"].shape == (V,)
        assert f["k_course"].shape == (F,) and f["k_wale"].shape == (F,)
        assert f["k_course"].dtype.kind == "i" and f["k_wale"].dtype.kind == "i"
        assert f["period_course"].shape == () and float(f["period_course"]) == 2.5
        assert f["period_wale"].shape == () and float(f["period_wale"]) == 3.0
        assert np.array_equal(f["faces"], mesh.faces)
        for form, P in (("course", 2.5), ("wale", 3.0)):
            curl = d1(mesh) @ f[f"sigma_{form}"] / P
            assert np.abs(curl - f[f"k_{form}"]).max() < 1e-9


def test_automatic_constraints_hold(planned):
    _, out, _, mesh = planned
    with np.load(out / "forms.npz") as f:
        sc, sw = f["sigma_course"], f["sigma_wale"]
        Pc, Pw = float(f["period_course"]), float(f["period_wale"])
    assert np.abs(sc[mesh.boundary_edges]).max() < 1e-9 * Pc  # boundary alignment
    # boundary-tight: from the root loop (α ≡ 0) to the other loop the integral is P(k + ½)
    from planner.constraints.paths import PathFinder, edge_path_row

    path = PathFinder(mesh).between_sets(mesh.loops[0].vertices, mesh.loops[1].vertices)
    e, c = edge_path_row(mesh, path)
    frac = (c @ sc[e]) / Pc - 0.5
    assert abs(frac - round(frac)) < 1e-9
    assert round(frac) == round(30.0 / 2.5 - 0.5)  # about height / P_c rows
    # wale closure: every loop integral is a whole number of wales, ≈ circumference / P_w
    for loop in mesh.loops:
        m = loop.integral(sw) / Pw
        assert abs(m - round(m)) < 1e-9
        assert abs(round(m)) == round(loop.length / Pw)


def test_report_json(planned):
    _, out, _, mesh = planned
    rep = json.loads((out / "report.json").read_text())
    names = [s["name"] for s in rep["stages"]]
    # the default time function is auto: the harmonic plan, measured, is even enough here
    assert names[:8] == ["load", "time", "guidance", "constraints", "solve course",
                         "solve wale", "time auto", "export"]
    auto = rep["extra"]["time_auto"]
    assert auto["chosen"] == "harmonic" and [t["time"] for t in auto["tried"]] == ["harmonic"]
    assert min(auto["tried"][0]["course_within_10pct"],
               auto["tried"][0]["wale_within_10pct"]) >= auto["share"]
    assert all(s["seconds"] >= 0 for s in rep["stages"])
    assert rep["seconds_total"] == pytest.approx(sum(s["seconds"] for s in rep["stages"]))
    assert rep["mesh"]["faces"] == mesh.n_faces
    for form in ("course", "wale"):
        fr = rep["forms"][form]
        assert fr["objective"] > 0 and fr["integers"] == 1 and fr["optimal"] is True
        assert fr["singular_faces"] == [] and fr["max_residual"] <= 1e-9 * fr["period"]
        assert fr["integrality"] <= 1e-9 and fr["max_residual_row"]
    assert "boundary_tight" in next(iter(rep["forms"]["course"]["integer_values"]))
    assert rep["artefacts"]["forms"] == "forms.npz"


def test_knit_graph_and_program(planned):
    from planner.knitgraph import read_knitgraph
    from planner.knitout import read_knitout

    _, out, _, _ = planned
    rep = json.loads((out / "report.json").read_text())
    assert rep["skipped"] == {}
    assert [s["name"] for s in rep["stages"]][8:] == ["trace", "check", "schedule", "verify",
                                                      "peer_check"]
    graph = read_knitgraph(out / "knitgraph.txt")
    assert graph.n == rep["extra"]["trace"]["nodes"] > 0
    assert rep["extra"]["check"]["ok"] is True and rep["extra"]["check"]["open_rows"] == 0
    assert rep["extra"]["edge_stats"]["course"]["count"] > 0
    assert (out / "knitgraph.png").stat().st_size > 0
    program = read_knitout(out / "program.k")
    assert len(program.instructions) > 0
    assert rep["extra"]["schedule"]["nodes"] == graph.n
    verify = rep["extra"]["verify"]  # the bed check and the proof are stages of every plan
    assert verify["wale_links"] == sum(1 for v in range(graph.n) for u in graph.col_in[v]
                                       if u >= 0)


FIG6 = """
[[face_index]]
face = {a}
index = 1

[[face_index]]
face = {b}
index = -1

[[level_set]]
name = "join-pair"
vertices = [{va}, {vb}]
"""


def test_constraints_file_pair_joined_by_a_level_set(tube, tmp_path, capsys):
    """The paper's Fig. 6 setting: a +1/−1 course pair at one height on opposite sides of a
    tube, joined by a level-set path, gives one short row and no helix."""
    _, obj, mesh = tube
    a, b = 2 * (6 * 16 + 0), 2 * (6 * 16 + 8)  # faces of ring 6 at angles 0 and π
    cons = tmp_path / "c.toml"
    cons.write_text(FIG6.format(a=a, b=b, va=mesh.faces[a][1], vb=mesh.faces[b][0]))
    out = tmp_path / "out"
    assert main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "2.5",
                 "--wale-width", "3", "--constraints", str(cons), "--no-render",
                 "--out", str(out)]) == 0, capsys.readouterr().err
    rep = json.loads((out / "report.json").read_text())
    course = rep["forms"]["course"]
    assert course["singular_faces"] == [a, b]
    assert course["max_residual"] <= 1e-9 * 2.5
    with np.load(out / "forms.npz") as f:
        assert f["k_course"][a] == 1 and f["k_course"][b] == -1
    assert rep["extra"]["check"]["ok"] is True and rep["extra"]["check"]["open_rows"] == 1


def test_constraints_file_root_loop_and_errors(tube, tmp_path, capsys):
    _, obj, _ = tube
    base = ["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "2.5",
            "--wale-width", "3", "--forms-only", "--no-render"]
    root = tmp_path / "root.toml"
    root.write_text("[options]\nroot_loop = 1\n")
    assert main(base + ["--constraints", str(root), "--out", str(tmp_path / "a")]) == 0
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    assert list(rep["forms"]["course"]["integer_values"]) == ["boundary_tight: loop 1→0"]
    bad = tmp_path / "bad.toml"
    bad.write_text("[[face_index]]\nface = 99999\nindex = 1\n")
    assert main(base + ["--constraints", str(bad), "--out", str(tmp_path / "b")]) == 3
    err = capsys.readouterr().err
    assert "face_index[0]" in err and "99999" in err
    assert main(base + ["--constraints", str(tmp_path / "none.toml"), "--out",
                        str(tmp_path / "c")]) == 3


def test_strategy_s2(tube, tmp_path, capsys):
    _, obj, mesh = tube
    assert main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "2.5",
                 "--wale-width", "3", "--strategy", "s2", "--no-render",
                 "--out", str(tmp_path)]) == 0, capsys.readouterr().err
    rep = json.loads((tmp_path / "report.json").read_text())
    assert "solve s2" in [s["name"] for s in rep["stages"]]
    assert rep["extra"]["s2"]["helices_after"] == 0
    assert rep["forms"]["course"]["integers"] >= mesh.n_faces  # every face index is free
    assert rep["extra"]["check"]["ok"] is True


def test_plan_mesh_on_a_cap_with_an_end_vertex(tmp_path):
    m = cap(6, 16, radius=20.0)
    res = plan_mesh(m, PlanParams(start=(0,), end_vertex=m.n_vertices - 1, course_height=4.0,
                                  wale_width=4.0, render=False, knit=False), tmp_path)
    assert res.forms.time[m.n_vertices - 1] == 1.0
    assert (tmp_path / "forms.npz").is_file() and not (tmp_path / "stripes.png").exists()
    # one boundary: wale closure on "all loops but one" leaves no integer, the rim integral is
    # then whatever Stokes makes it: Σ k_w P_w (0 here: no singular faces given)
    assert res.report.forms["wale"].integers == 0
    assert res.mesh.loops[0].integral(res.forms.sigma_wale) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("argv, code, words", [
    (["--start", "5", "--end", "1"], 3, "start loop 5 does not exist"),
    (["--start", "0", "--end", "0"], 3, "both a start and an end loop"),
    (["--start", "x", "--end", "1"], 2, ""),
    (["--start", "0", "--end", "1", "--end-vertex", "3"], 2, ""),
    (["--start", "0"], 2, ""),
])
def test_cli_bad_choices(tube, tmp_path, capsys, argv, code, words):
    _, obj, _ = tube
    base = ["plan", str(obj), "--course-height", "2", "--wale-width", "2", "--out",
            str(tmp_path / "o")]
    try:
        got = main(base + argv)
    except SystemExit as exc:  # argparse usage errors
        got = exc.code
    assert got == code
    assert words in capsys.readouterr().err


def test_cli_bad_mesh_and_bad_numbers(tmp_path, capsys):
    bad = tmp_path / "closed.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n")
    assert main(["plan", str(bad), "--start", "0", "--end", "1", "--course-height", "2",
                 "--wale-width", "2", "--out", str(tmp_path / "o")]) == 3
    assert "closed" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["plan", str(bad), "--start", "0", "--end", "1", "--course-height", "-2",
              "--wale-width", "2", "--out", str(tmp_path / "o")])
    assert info.value.code == 2


def test_params_are_checked():
    with pytest.raises(InputError, match="course-height"):
        PlanParams(start=(0,), end=(1,), course_height=0.0)
    with pytest.raises(InputError, match="strategy"):
        PlanParams(start=(0,), end=(1,), strategy="s3")
    m = cylinder(5, 8)
    with pytest.raises(TimeFunctionError):
        plan_mesh(m, PlanParams(start=(0,)), "/nonexistent-not-written")


def test_cli_mesh_json(tube, capsys):
    _, obj, mesh = tube
    assert main(["mesh", str(obj), "--json", "--scale", "2"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert set(facts) == {"vertices", "faces", "loops", "bbox", "area", "median_edge"}
    assert (facts["vertices"], facts["faces"]) == (mesh.n_vertices, mesh.n_faces)
    # size in mm after --scale, against trimesh's own area and bounds
    import trimesh

    ref = trimesh.Trimesh(2 * mesh.vertices, mesh.faces, process=False)
    assert facts["area"] == pytest.approx(ref.area)
    assert facts["bbox"]["size"] == pytest.approx(list(ref.extents))
    assert facts["bbox"]["min"] == pytest.approx(list(ref.bounds[0]))
    assert facts["median_edge"] == pytest.approx(float(np.median(ref.edges_unique_length)))
    for lp, ref in zip(facts["loops"], mesh.loops, strict=True):
        assert set(lp) == {"id", "vertices", "length", "centroid"}
        assert lp["length"] == pytest.approx(2 * ref.length)
        assert lp["centroid"] == pytest.approx(list(2 * ref.centroid))
    assert main(["mesh", str(obj)]) == 0
    assert "loop 1:" in capsys.readouterr().out


def test_helical_plan_is_refused_with_a_hint_for_the_strategy(tube, tmp_path, capsys):
    """An offset +1/−1 course pair with nothing joining it (paper Fig. 6 left) traces to a
    helix: S1 is refused (exit 3) naming the helix and pointing at the ways out."""
    _, obj, mesh = tube
    a, b = 2 * (3 * 16 + 0), 2 * (9 * 16 + 8)  # ring 3 at angle 0, ring 9 at angle π
    cons = tmp_path / "c.toml"
    cons.write_text(FIG6.split("[[level_set]]")[0].format(a=a, b=b))
    out = tmp_path / "out"
    code = main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "2.5",
                 "--wale-width", "3", "--constraints", str(cons), "--no-render",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3, err
    assert "not knittable" in err and "helix" in err
    assert "--strategy s2" in err and "--auto-pair" in err
    rep = json.loads((out / "report.json").read_text())
    assert rep["extra"]["check"]["ok"] is False
    assert not (out / "program.k").exists()
