"""The bundled garments: meshes in millimetres that match their measurements, the plan arguments
that knit them, each one planned with S2 (helix-free, passing the check), encoded and knitted on
a ``knit-sim`` process through the CLI, and every bad request refused in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks.sweep import Case, Simulator, run_case
from planner.garments import GARMENTS, GarmentError, make_garment
from planner.mesh.load import load_mesh
from station.cli import main

NAMES = sorted(GARMENTS)


def test_the_catalogue_has_the_garments_the_shop_asked_for():
    assert set(NAMES) == {"sleeve", "sock", "mitten", "glove", "hat", "sweater"}


@pytest.mark.parametrize("name", NAMES)
def test_garment_mesh_matches_its_measurements_and_openings(name, tmp_path):
    g = make_garment(name)
    m = g.mesh
    assert m.n_faces > 200
    # one opening to start at; ends at openings or closed tips, never both missing
    assert len(g.start) == 1 and (g.end or g.end_vertices)
    assert sorted(g.start + g.end) == [lp.id for lp in m.loops]
    # the start loop's length is the circumference the garment was asked for (±8 %)
    start = next(lp for lp in m.loops if lp.id == g.start[0])
    asked = {"sleeve": "wrist_circumference", "sock": "leg_circumference",
             "mitten": "wrist_circumference", "glove": "wrist_circumference",
             "hat": "head_circumference", "sweater": "chest_circumference"}[name]
    assert start.length == pytest.approx(g.values[asked], rel=0.08)
    # the written OBJ reads back as the same mesh, with the same loop ids and tips
    path = tmp_path / f"{name}.obj"
    path.write_text(g.obj_text(), encoding="utf-8")
    back = load_mesh(path)
    assert (back.n_vertices, back.n_faces) == (m.n_vertices, m.n_faces)
    assert np.allclose(back.vertices, m.vertices, atol=1e-4)
    assert [lp.id for lp in back.loops] == [lp.id for lp in m.loops]


@pytest.mark.parametrize("name", ["sock", "mitten", "glove", "hat"])
def test_closed_tips_are_the_protrusion_tips_found_from_the_cuff(name):
    """The builder's tips agree with ``planner.ends`` (geodesic far points from the cuff,
    what ``plan --end-tips`` would choose), found without knowing how the mesh was built."""
    from planner.ends import protrusion_tips

    g = make_garment(name)
    v = g.mesh.vertices
    expected = {"sock": 1, "mitten": 2, "glove": 5, "hat": 1}[name]
    assert len(g.end_vertices) == expected
    found = protrusion_tips(g.mesh, g.start)
    assert len(found) == expected
    for tip in g.end_vertices:
        # on the same protrusion: within three mesh edges (the sock's toe is round, its
        # geodesic far point sits a little below the cap's pole)
        assert np.linalg.norm(v[found] - v[tip], axis=1).min() <= 3 * g.values["edge"]


def test_measurements_change_the_mesh():
    short, long_ = make_garment("sock", {"leg_length": 120}), make_garment("sock",
                                                                           {"leg_length": 240})
    assert np.ptp(long_.mesh.vertices[:, 2]) > np.ptp(short.mesh.vertices[:, 2]) + 100


@pytest.mark.parametrize("overrides, words", [
    ({"leg_length": 5}, "leg_length = 5 is outside 40..600 mm"),
    ({"leg_lenght": 100}, "no measurement 'leg_lenght'"),
    ({"leg_length": float("nan")}, "leg_length = nan"),
])
def test_bad_measurements_are_refused(overrides, words):
    with pytest.raises(GarmentError, match=words):
        make_garment("sock", overrides)


def test_cli_lists_writes_and_refuses(tmp_path, capsys):
    assert main(["garment"]) == 0
    out = capsys.readouterr().out
    assert all(f"{n}:" in out for n in NAMES) and "finger_length" in out
    target = tmp_path / "g.obj"
    assert main(["garment", "glove", "--out", str(target), "--set", "finger_length=70",
                 "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert set(plan) >= {"mesh", "start", "end", "end_vertices", "end_tips", "course_height",
                         "wale_width"}
    assert plan["mesh"] == str(target) and target.is_file()
    assert len(plan["end_vertices"]) == 5 and plan["values"]["finger_length"] == 70
    for argv, words in [
        (["garment", "glov", "--out", str(target)], "no garment 'glov'"),
        (["garment", "sock"], "give --out FILE.obj"),
        (["garment", "sock", "--out", str(tmp_path / "x.stl")], "must be an .obj"),
        (["garment", "sock", "--out", str(target), "--set", "leg_length=1"], "outside"),
    ]:
        assert main(argv) == 3, argv
        assert words in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["garment", "sock", "--out", str(target), "--set", "leg_length"])
    assert "is not KEY=NUMBER" in capsys.readouterr().err


def test_queue_add_garment_queues_its_plan_arguments(tmp_path, capsys):
    root = str(tmp_path / "root")
    assert main(["queue", "--data-root", root, "add", "--garment", "mitten", "--set",
                 "thumb_length=50", "--copies", "2"]) == 0
    assert main(["queue", "--data-root", root, "list", "--json"]) == 0
    out = capsys.readouterr().out
    (job,) = json.loads(out.strip().splitlines()[-1])["jobs"]
    built = make_garment("mitten", {"thumb_length": 50})
    assert job["name"] == "mitten" and job["copies"] == 2
    assert job["params"]["strategy"] == "s2" and job["params"]["time"] == "auto"
    assert list(job["params"]["end_vertices"]) == built.end_vertices
    mesh = load_mesh(f"{job['folder']}/mesh.obj")
    assert mesh.n_vertices == built.mesh.n_vertices
    assert main(["queue", "--data-root", root, "show", str(job["id"])]) == 0
    assert "/garments/mitten-" in capsys.readouterr().out  # the history names the source
    assert main(["queue", "--data-root", root, "add", "--garment", "sock", "--end", "1"]) == 3
    assert "drop --end" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["queue", "--data-root", root, "add", "x.obj", "--garment", "sock"])
    assert info.value.code == 2 and "one of them" in capsys.readouterr().err


def test_the_demo_sleeve_is_the_sleeve_garment():
    from station.data import DEMO_MESH
    from station.data.make_sleeve import sleeve_text

    assert DEMO_MESH.read_text(encoding="utf-8") == sleeve_text()


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    s = Simulator(tmp_path_factory.mktemp("sim"))
    yield s
    assert s.close() == 0


@pytest.mark.integration
@pytest.mark.parametrize("name", NAMES)
def test_each_garment_plans_helix_free_and_knits_on_the_simulator(name, sim, tmp_path,
                                                                  capsys):
    """Through the CLI, as an operator runs it: garment → plan --strategy s2 → fidelity →
    dat → decode → send to knit-sim over TCP → every course knitted, fabric as planned."""
    assert main(["garment", name, "--out", str(tmp_path / f"{name}.obj"), "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["course_height"] == plan["wale_width"]
    case = Case(name, tmp_path / f"{name}.obj", 1.0, plan["course_height"],
                tuple(plan["start"]), tuple(plan["end"]), plan["end_vertices"] or None,
                time=plan["time"])
    o = run_case(case, tmp_path / "out", sim)
    assert o.failures == [], o.failures
    f = o.figures
    assert f["helices"][1] == 0 and f["nodes"] > 300
    assert f["roundtrip"] and f["fabric_match"]
    assert f["courses"][0] == f["courses"][1] > 0
    # all, course, wale within 10 % of their target: 90 % each with the garment's own plan
    # arguments (time auto: the mitten and the sweater plan distance; benchmarks.garments)
    assert min(f["within"]) >= 0.90, f["within"]
