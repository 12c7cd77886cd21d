"""``plan --auto-pair`` end to end on the curved cylinder (tests/data), the course-period convention
in --help and report.json, and the constraints file's root loop."""

from __future__ import annotations

import json

import numpy as np
import pytest
from material import MESHES

from planner.errors import InputError
from planner.pipeline import PlanParams
from station.cli import main

CURVED = MESHES / "curved-cylinder-9x6.obj"
P = 0.35


@pytest.fixture(scope="module")
def paired(tmp_path_factory):
    out = tmp_path_factory.mktemp("autopair")
    code = main(["plan", str(CURVED), "--start", "0", "--end", "1",
                 "--course-height", str(P), "--wale-width", str(P), "--strategy", "s1",
                 "--auto-pair", "--no-render", "--out", str(out)])
    return code, out


def test_auto_pair_plans_the_curved_cylinder_to_a_knittable_program(paired):
    code, out = paired
    assert code == 0
    rep = json.loads((out / "report.json").read_text())
    ap = rep["extra"]["auto_pair"]
    assert ap["source"] == "s2" and len(ap["pairs"]) >= 1  # the bend needs short rows
    with np.load(out / "forms.npz") as f:
        k = f["k_course"]
        faces = f["faces"]
        nv = len(f["vertices"])
    for p in ap["pairs"]:  # every pair is a +1/−1 course pair kept by S1
        assert k[p["plus"]] == 1 and k[p["minus"]] == -1 and p["reeb_distance"] >= 0
    assert sorted(rep["forms"]["course"]["singular_faces"]) == sorted(
        [p["plus"] for p in ap["pairs"]] + [p["minus"] for p in ap["pairs"]])
    apart = [p for p in ap["pairs"] if not set(faces[p["plus"]]) & set(faces[p["minus"]])]
    assert len(ap["level_sets"]) == len(apart)  # pairs sharing no corner get a level-set join
    for p in apart:
        assert any(f"(faces {p['plus']}, {p['minus']})" in ls["label"] for ls in ap["level_sets"])
    course_rows = rep["forms"]["course"]
    assert course_rows["max_residual"] <= 1e-9 * P and course_rows["integrality"] <= 1e-9
    for ls in ap["level_sets"]:  # each join runs between two distinct mesh vertices
        a, b = ls["vertices"][0], ls["vertices"][-1]
        assert a != b and 0 <= min(a, b) and max(a, b) < nv
    assert "solve auto-pair" in [s["name"] for s in rep["stages"]]
    assert rep["extra"]["check"]["ok"] is True
    assert (out / "program.k").is_file() and (out / "knitgraph.txt").is_file()


def test_auto_pair_needs_s1_and_a_known_source(tmp_path, capsys):
    base = ["plan", str(CURVED), "--start", "0", "--end", "1", "--course-height",
            str(P), "--wale-width", str(P), "--auto-pair", "--out", str(tmp_path)]
    assert main(base + ["--strategy", "s2"]) == 3
    assert "--auto-pair" in capsys.readouterr().err
    with pytest.raises(InputError, match="unknown pair source 'reeb'"):
        PlanParams(start=(0,), end=(1,), auto_pair=True, pair_source="reeb")


def test_course_period_convention_in_help_and_report(paired, capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "2 machine courses" in text and "P_c/2" in text
    rep = json.loads((paired[1] / "report.json").read_text())
    c = rep["courses"]
    assert c["course_period"] == P and c["machine_courses_per_row"] == 2
    assert c["machine_course_height"] == pytest.approx(P / 2)
    assert "machine courses" in (PlanParams.__doc__ or "")


def test_file_without_root_loop_is_rooted_on_the_start_loop(tmp_path, capsys):
    base = ["plan", str(CURVED), "--end", "0", "--start", "1", "--course-height",
            str(P), "--wale-width", str(P), "--forms-only", "--no-render"]
    opts = tmp_path / "opts.toml"
    opts.write_text("[options]\nboundary_tight = true\n")
    assert main(base + ["--constraints", str(opts), "--out", str(tmp_path / "a")]) == 0
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    assert list(rep["forms"]["course"]["integer_values"]) == ["boundary_tight: loop 1→0"]
    opts.write_text("[options]\nroot_loop = 0\n")
    assert main(base + ["--constraints", str(opts), "--out", str(tmp_path / "b")]) == 0
    rep = json.loads((tmp_path / "b" / "report.json").read_text())
    assert list(rep["forms"]["course"]["integer_values"]) == ["boundary_tight: loop 0→1"]
