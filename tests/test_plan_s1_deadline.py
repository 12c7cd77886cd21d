"""``knit-station plan --s1-deadline``: an S1 search stopped by its deadline is reported as such
on stdout, in the stage log and in report.json, never silently; bad values are refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.errors import InputError
from planner.mesh.generate import cylinder
from planner.params import PlanParams
from station.cli import main


def write_obj(path, mesh):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def placements_toml(mesh, count: int, seed: int = 3) -> str:
    rng = np.random.default_rng(seed)
    faces = rng.choice(mesh.n_faces, count, replace=False)
    bary = rng.dirichlet([2.0, 2.0, 2.0], size=count)
    return "".join(f"[[placement]]\npoint = {{face = {int(f)}, bary = [{float(b[0])!r}, "
                   f"{float(b[1])!r}, {float(b[2])!r}]}}\n\n"
                   for f, b in zip(faces, bary, strict=True))


@pytest.fixture(scope="module")
def tube(tmp_path_factory):
    d = tmp_path_factory.mktemp("s1deadline")
    mesh = cylinder(27, 10, radius=1.0, height=6.0)
    return d, write_obj(d / "tube.obj", mesh), mesh


def plan(obj, out, cons, deadline, capsys):
    code = main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "0.3",
                 "--wale-width", "0.6", "--constraints", str(cons), "--forms-only",
                 "--no-render", "--s1-deadline", str(deadline), "--out", str(out)])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return cap, json.loads((out / "report.json").read_text())


def test_deadline_reached_is_said_on_stdout_log_and_report(tube, tmp_path, capsys):
    d, obj, mesh = tube
    cons = tmp_path / "many.toml"
    cons.write_text(placements_toml(mesh, 70))  # 71 integers: far more than 0.05 s to prove
    cap, rep = plan(obj, tmp_path / "out", cons, 0.05, capsys)
    solver = rep["forms"]["course"]["solver"]
    assert solver["proven"] is False and solver["stopped_by"] == "deadline"
    assert rep["forms"]["course"]["optimal"] is False
    assert solver["proven_lower_bound"] <= rep["forms"]["course"]["objective"]
    assert solver["gap"] >= 0
    note = solver["note"]
    assert note.startswith("S1 integers: best found, not proven optimal after")
    assert f"course: {note}" in cap.out  # the CLI's summary line
    assert "not proven optimal" in cap.err  # the stage log
    assert rep["params"]["s1_deadline"] == 0.05
    wale = rep["forms"]["wale"]["solver"]  # few integers: proven, and said so
    assert wale["proven"] is True and wale["note"].startswith("S1 integers: proven optimal")


def test_deadline_not_reached_is_proven(tube, tmp_path, capsys):
    d, obj, mesh = tube
    cons = tmp_path / "few.toml"
    cons.write_text(placements_toml(mesh, 8))
    cap, rep = plan(obj, tmp_path / "out", cons, 30, capsys)
    solver = rep["forms"]["course"]["solver"]
    assert solver["proven"] is True and solver["gap"] == 0.0 and solver["stopped_by"] == ""
    assert "not proven" not in cap.out


@pytest.mark.parametrize("value", [0, -1.0, float("nan"), float("inf"), True])
def test_bad_deadline_is_refused_with_the_reason(value):
    with pytest.raises(InputError, match="s1-deadline"):
        PlanParams(start=(0,), end=(1,), s1_deadline=value)


def test_cli_refuses_a_bad_deadline(tube, tmp_path, capsys):
    _, obj, _ = tube
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(obj), "--start", "0", "--end", "1", "--course-height", "0.3",
              "--wale-width", "0.6", "--s1-deadline", "0", "--out", str(tmp_path / "o")])
    assert exc.value.code != 0
    assert "must be a positive number" in capsys.readouterr().err
