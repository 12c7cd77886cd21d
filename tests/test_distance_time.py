"""Distance time function and balanced end loops (``planner.timefunction``): exact cases,
the sphere's geodesic distance as the oracle, the fallbacks, the plan option."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_timefunction import bottom_top  # the end loops of a generated tube

from planner.errors import InputError
from planner.garments import make_garment
from planner.guidance import face_gradients
from planner.mesh.generate import cap, cylinder
from planner.params import PlanParams
from planner.timefunction import (
    TimeFunctionError,
    distance_time,
    end_loop_values,
    harmonic_time,
    time_function,
)


def test_straight_cylinder_distance_is_height():
    m = cylinder(12, 9, height=4.0)
    b, t = bottom_top(m)
    h = distance_time(m, [b], [t])
    assert np.abs(h - m.vertices[:, 2] / 4.0).max() < 1e-9


def test_hemisphere_distance_follows_the_great_circles():
    # oracle: on a unit hemisphere the geodesic distance from the rim (equator) is the
    # latitude asin(z), π/2 at the pole; the heat method with t = edge² smooths it a little
    m = cap(24, 64)
    pole = int(np.argmax(m.vertices[:, 2]))
    h = distance_time(m, [0], end_vertex=pole)
    exact = np.arcsin(np.clip(m.vertices[:, 2], -1, 1)) / (np.pi / 2)
    assert h[pole] == 1.0 and (h[m.loops[0].vertices] == 0).all()
    assert np.abs(h - exact).max() < 0.03
    # and, unlike the harmonic time, its gradient is one length unit per unit distance
    g = np.linalg.norm(face_gradients(m, h * np.pi / 2), axis=1)
    assert np.median(np.abs(g - 1)) < 0.02
    gh = np.linalg.norm(face_gradients(m, harmonic_time(m, [0], end_vertex=pole) * np.pi / 2),
                        axis=1)
    assert np.median(np.abs(gh - 1)) > 0.1


def test_sweater_end_loops_are_balanced_by_distance():
    g = make_garment("sweater")
    m, start, end = g.mesh, list(g.start), list(g.end)
    values = end_loop_values(m, start, end)
    assert values.max() == 1.0 and 0.5 < values.min() < 0.8  # the neck is nearer than a cuff
    h = harmonic_time(m, start, end)
    for e, v in zip(end, values, strict=True):
        assert np.allclose(h[m.loops[e].vertices], v)
    flat = harmonic_time(m, start, end, balance_ends=False)
    assert all((flat[m.loops[e].vertices] == 1).all() for e in end)
    d = distance_time(m, start, end)
    assert all(np.isclose(d[m.loops[e].vertices], d[m.loops[e].vertices][0]).all()
               for e in end) and max(d[m.loops[e].vertices][0] for e in end) == 1.0


def test_an_end_that_is_no_maximum_falls_back_to_harmonic():
    # a vertex half-way up a cylinder is no local maximum of the distance from the bottom
    m = cylinder(12, 9, height=4.0)
    b, _ = bottom_top(m)
    mid = int(np.argmin(np.abs(m.vertices[:, 2] - 2.0)))
    assert np.array_equal(distance_time(m, [b], end_vertex=mid),
                          harmonic_time(m, [b], end_vertex=mid))


def test_time_function_picks_and_names_the_kind():
    m = cylinder(6, 8)
    b, t = bottom_top(m)
    assert np.array_equal(time_function(m, [b], [t], kind="distance"), distance_time(m, [b], [t]))
    assert np.array_equal(time_function(m, [b], [t]), harmonic_time(m, [b], [t]))
    with pytest.raises(TimeFunctionError, match="unknown time function 'heat'"):
        time_function(m, [b], [t], kind="heat")
    with pytest.raises(TimeFunctionError, match="'auto' is chosen by planner.pipeline"):
        time_function(m, [b], [t], kind="auto")
    with pytest.raises(TimeFunctionError, match="no end given"):
        distance_time(m, [b])
    with pytest.raises(InputError, match="unknown time function 'heat' .*--time harmonic"):
        PlanParams(start=(0,), end=(1,), time="heat")


def test_plan_time_flag_writes_the_distance_time(tmp_path, capsys):
    from material import MESHES

    from planner.mesh.load import load_mesh
    from station.cli import main

    obj = MESHES / "misc-cactus.obj"
    base = ["plan", str(obj), "--start", "0", "--end", "1,2", "--course-height", "0.5",
            "--wale-width", "0.5", "--forms-only", "--no-render"]
    assert main(base + ["--time", "distance", "--out", str(tmp_path / "d")]) == 0
    rep = json.loads((tmp_path / "d" / "report.json").read_text())
    assert rep["params"]["time"] == "distance"
    m = load_mesh(obj)
    with np.load(tmp_path / "d" / "forms.npz") as f:
        assert np.allclose(f["time"], distance_time(m, [0], [1, 2]))
        assert not np.allclose(f["time"], harmonic_time(m, [0], [1, 2]))
    with pytest.raises(SystemExit):
        main(base + ["--time", "heat", "--out", str(tmp_path / "e")])
    assert "invalid choice: 'heat'" in capsys.readouterr().err
