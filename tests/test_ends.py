"""Protrusion tips as end vertices: found on a bumpy cap, several end vertices in h, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.ends import EndTipsError, protrusion_tips
from planner.errors import InputError
from planner.mesh.generate import cap
from planner.mesh.record import build_mesh
from planner.pipeline import PlanParams
from planner.timefunction import TimeFunctionError, harmonic_time
from station.cli import main

BUMPS = (np.array([1.0, 0.0, 1.0]) / np.sqrt(2), np.array([-1.0, 0.0, 1.0]) / np.sqrt(2))


def _bumpy_cap():
    """A hat (rim at z = 0, pole on top) with two long fingers at 45° latitude either side."""
    base = cap(rings=16, around=32)
    v = base.vertices.copy()
    u = v / np.linalg.norm(v, axis=1)[:, None]
    for b in BUMPS:
        v += (1.5 * np.exp(-(np.arccos(np.clip(u @ b, -1, 1)) / 0.25) ** 2))[:, None] * u
    return build_mesh(v, base.faces)


def test_tips_are_the_finger_ends_and_the_pole():
    mesh = _bumpy_cap()
    tips = protrusion_tips(mesh, [0])
    u = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1)[:, None]
    # the two farthest tips sit on the two fingers' axes (within one ring of latitude)
    angles = np.arccos(np.clip(u[tips[:2]] @ np.array(BUMPS).T, -1, 1))
    assert sorted(np.argmin(angles, axis=1).tolist()) == [0, 1]
    assert angles.min(axis=1).max() < np.pi / 2 / 16 + 1e-9
    assert tips[2:] == [mesh.n_vertices - 1]  # the pole (cap() puts it last): shallower


def test_a_plain_cap_has_one_tip_its_pole():
    mesh = cap(rings=10, around=24)
    assert protrusion_tips(mesh, [0]) == [mesh.n_vertices - 1]


def test_a_large_radius_merges_tips_and_depth_drops_shallow_ones():
    mesh = _bumpy_cap()
    tips = protrusion_tips(mesh, [0])
    assert protrusion_tips(mesh, [0], radius=0.9) == tips[:2]  # the pole is near a finger
    assert protrusion_tips(mesh, [0], depth=0.95) == tips[:2]  # the pole is shallower


@pytest.mark.parametrize("kw", [{"radius": 0.0}, {"radius": 1.5}, {"depth": -0.1}])
def test_bad_tip_parameters(kw):
    with pytest.raises(EndTipsError, match="fractions of the largest distance"):
        protrusion_tips(cap(), [0], **kw)


def test_tips_need_a_start_loop():
    with pytest.raises(EndTipsError, match="start loop"):
        protrusion_tips(cap(), [3])


def test_time_function_with_several_end_vertices():
    mesh = _bumpy_cap()
    tips = protrusion_tips(mesh, [0])
    h = harmonic_time(mesh, [0], (), tips)
    assert np.allclose(h[tips], 1.0) and np.allclose(h[mesh.loops[0].vertices], 0.0)
    assert h.min() > -0.05 and h.max() < 1.05
    one = harmonic_time(mesh, [0], (), tips[0])
    assert np.array_equal(one, harmonic_time(mesh, [0], (), [tips[0]]))
    # the other finger is nearly flat with one end; with all tips it rises to 1
    assert one[tips[1]] < 0.9
    with pytest.raises(TimeFunctionError, match="given twice"):
        harmonic_time(mesh, [0], (), [tips[0], tips[0]])
    with pytest.raises(TimeFunctionError, match="lies on a start loop"):
        harmonic_time(mesh, [0], (), [tips[0], int(mesh.loops[0].vertices[0])])


def test_plan_params_take_one_way_to_end():
    with pytest.raises(InputError, match="one way to end"):
        PlanParams(start=(0,), end=(1,), end_tips=True)
    with pytest.raises(InputError, match="one way to end"):
        PlanParams(start=(0,), end_vertices=(3, 4), end_tips=True)
    with pytest.raises(InputError, match="not both"):
        PlanParams(start=(0,), end_vertex=3, end_vertices=(3, 4))


def _write_obj(path, mesh):
    with open(path, "w") as f:
        for x in mesh.vertices:
            f.write(f"v {x[0]:.9g} {x[1]:.9g} {x[2]:.9g}\n")
        for t in mesh.faces:
            f.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")


def test_cli_plan_with_end_tips_and_end_vertex_lists(tmp_path, capsys):
    mesh = _bumpy_cap()
    path = tmp_path / "hat.obj"
    _write_obj(path, mesh)
    common = ["--start", "0", "--course-height", "0.2", "--wale-width", "0.2", "--forms-only",
              "--no-render"]
    assert main(["plan", str(path), "--end-tips", *common, "--out", str(tmp_path / "a")]) == 0
    rep = json.loads((tmp_path / "a" / "report.json").read_text())
    tips = protrusion_tips(mesh, [0])
    assert rep["extra"]["end_vertices"] == {"vertices": tips, "source": "tips"}
    listed = ",".join(str(v) for v in tips)
    assert main(["plan", str(path), "--end-vertex", listed, *common, "--out",
                 str(tmp_path / "b")]) == 0
    rep_b = json.loads((tmp_path / "b" / "report.json").read_text())
    assert rep_b["extra"]["end_vertices"] == {"vertices": tips, "source": "given"}
    assert rep_b["params"]["end_vertices"] == tips and rep_b["params"]["end_vertex"] is None
    h_a = np.load(tmp_path / "a" / "forms.npz")["time"]
    h_b = np.load(tmp_path / "b" / "forms.npz")["time"]
    assert np.array_equal(h_a, h_b)
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["plan", str(path), "--end-vertex", "3,x", *common, "--out", str(tmp_path / "c")])
    assert "comma-separated list" in capsys.readouterr().err
