"""``plan --strategy s1 --auto-pair`` on meshes with one opening ending at every tip (issue 11,
item 4): helix-free, no dead ends, a program written; the pair level sets carry S2's values.

The BFF hemisphere (tests/data) runs by default in a child process; the sock and the bunny
(../shared) are corpus cases.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from material import MESHES

from planner.constraints import ConstraintSet, LevelSet, compile_system
from planner.guidance import guidance_forms
from planner.mesh.load import load_mesh
from planner.s2 import plan_s2
from planner.s2.autopair import auto_pair_s1
from planner.timefunction import harmonic_time


def _plan_tips(mesh, period: float, out) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "station.cli", "plan", str(mesh), "--start",
                           "0", "--end-tips", "--course-height", str(period), "--wale-width",
                           str(period), "--strategy", "s1", "--auto-pair", "--no-render",
                           "--out", str(out)], capture_output=True, text=True, timeout=900)


def _assert_helix_free_plan(run: subprocess.CompletedProcess, out) -> dict:
    assert run.returncode == 0, run.stdout + run.stderr
    rep = json.loads((out / "report.json").read_text())
    check = rep["extra"]["check"]
    assert check["ok"] and check["helices"] == [] and check["dead_ends"] == []
    assert (out / "program.k").stat().st_size > 0
    return rep


def test_auto_pair_with_end_tips_on_a_cap(tmp_path):
    out = tmp_path / "cap"
    rep = _assert_helix_free_plan(_plan_tips(MESHES / "hemisphere-bff.obj", 0.03, out), out)
    assert rep["extra"]["end_vertices"]["source"] == "tips"


def test_pair_level_sets_keep_the_values_of_the_s2_form():
    """Independent of the solver: the values S1 was given are ∫γσ of S2's course form along
    each pair's path, and S1's form meets every one of them."""
    mesh = load_mesh(MESHES / "curved-cylinder-9x6.obj")
    h = harmonic_time(mesh, [0], [1], None)
    oc, ow = guidance_forms(mesh, h)
    p = 0.35
    r = auto_pair_s1(mesh, oc, ow, None, p, p, time=h)
    sets = [c for c in r.constraints.entries if isinstance(c, LevelSet)]
    assert sets and r.check.ok
    system = compile_system(mesh, r.constraints, "course", p)
    rows = {lab.split(":")[0]: i for i, lab in enumerate(system.row_labels)}
    s2 = plan_s2(mesh, oc, ow, ConstraintSet(), p, p, time=h)  # what auto-pair ran first
    for c in sets:
        row = system.A[rows[c.label]]
        assert abs(float((row @ s2.sigma_c).ravel()[0]) - c.value) < 1e-9 * p
        assert abs(float((row @ r.solution.course.sigma).ravel()[0]) - c.value) < 1e-6 * p


@pytest.mark.corpus
@pytest.mark.slow
@pytest.mark.parametrize("name, period", [("sock2-tri", 0.195), ("bunny-open-base", 4.42)])
def test_auto_pair_with_end_tips_on_the_sock_and_the_bunny(shared, tmp_path, name, period):
    out = tmp_path / name
    mesh = shared / "meshes" / "derived" / f"{name}.obj"
    _assert_helix_free_plan(_plan_tips(mesh, period, out), out)
