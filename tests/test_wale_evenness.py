"""Issue 11 item 6: wale edges within 10 % of their target with the distance time function
(``plan --time distance``), where the harmonic time left the share short (the mitten 89 %, the
sweater 84–88 % at their default periods, benchmarks.evenness)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.garments import make_garment
from planner.guidance import guidance_forms
from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.deadends import dead_ends
from planner.knitgraph.stats import edge_stats
from planner.s2 import plan_s2
from planner.timefunction import time_function
from planner.trace.relax import relax_rows
from station.cli import main


def test_mitten_wales_within_ten_percent_with_the_distance_time():
    g = make_garment("mitten")
    m, P = g.mesh, float(g.values["course_height"])
    h = time_function(m, list(g.start), list(g.end), list(g.end_vertices) or None, "distance")
    oc, ow = guidance_forms(m, h)
    res = plan_s2(m, oc, ow, None, P, P, time=h)
    tr = res.trace
    assert res.helices_after == 0 and check_knitgraph(tr.graph, tr.row_ends).ok
    assert len(dead_ends(tr.graph)) == 0
    st = edge_stats(relax_rows(m, tr, P, P).graph(tr.graph), P, P)  # the positions plan writes
    assert st.wale.within >= 0.90 and st.course.within >= 0.90, (st.course.within,
                                                                  st.wale.within)


def plan_garment_cli(name: str, tmp_path, capsys, *extra: str):
    """``garment NAME --json`` then ``plan`` with the arguments it printed (S2, no pictures,
    ``extra`` added), as an operator runs them; (output folder, its report.json)."""
    obj = tmp_path / f"{name}.obj"
    assert main(["garment", name, "--out", str(obj), "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    ends = (["--end", ",".join(map(str, a["end"]))] if a["end"]
            else ["--end-vertex", ",".join(map(str, a["end_vertices"]))])
    out = tmp_path / "plan"
    assert main(["plan", str(obj), "--start", ",".join(map(str, a["start"])), *ends,
                 "--course-height", str(a["course_height"]),
                 "--wale-width", str(a["wale_width"]), "--strategy", "s2", "--no-render",
                 *extra, "--out", str(out)]) == 0
    return out, json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_sweater_plan_with_distance_time_meets_both_shares(tmp_path, capsys):
    """Through the CLI as an operator runs it: garment → plan --time distance → check."""
    out, report = plan_garment_cli("sweater", tmp_path, capsys, "--time", "distance")
    es = report["extra"]["edge_stats"]
    assert es["wale"]["within_10pct"] >= 0.90 and es["course"]["within_10pct"] >= 0.90
    assert report["params"]["time"] == "distance"
    assert main(["check", str(out / "knitgraph.txt")]) == 0


def _plan_garment(name: str, time: str, out):
    from planner.pipeline import PlanParams, plan_mesh

    g = make_garment(name)
    P = float(g.values["course_height"])
    params = PlanParams(start=tuple(g.start), end=tuple(g.end),
                        end_vertices=tuple(g.end_vertices), course_height=P, wale_width=P,
                        strategy="s2", time=time, render=False, verify=False, knit=False)
    return plan_mesh(g.mesh, params, out)


def test_auto_time_plans_distance_where_the_harmonic_wales_are_short(tmp_path):
    """The mitten: harmonic 89.6 % wale (short), distance 95.6 %: auto keeps distance."""
    result = _plan_garment("mitten", "auto", tmp_path)
    report = result.report
    auto = report.extra["time_auto"]
    assert [t["time"] for t in auto["tried"]] == ["harmonic", "distance"]
    harmonic, distance = auto["tried"]
    assert min(harmonic["course_within_10pct"], harmonic["wale_within_10pct"]) < 0.9
    assert auto["chosen"] == "distance"
    assert min(distance["course_within_10pct"], distance["wale_within_10pct"]) >= 0.9
    # the kept plan is the one measured: its forms follow the distance time
    g = make_garment("mitten")
    h = time_function(g.mesh, list(g.start), list(g.end), list(g.end_vertices) or None,
                      "distance")
    assert np.allclose(result.forms.time, h)
    assert report.extra["s2"]["helices_after"] == 0


def test_auto_time_stops_at_harmonic_where_it_is_even(tmp_path):
    report = _plan_garment("sleeve", "auto", tmp_path).report
    auto = report.extra["time_auto"]
    assert auto["chosen"] == "harmonic" and len(auto["tried"]) == 1


def test_plan_without_time_is_auto_and_writes_what_auto_measured(tmp_path, capsys):
    """``plan`` with no ``--time`` (the operator's default) on the mitten: auto, the distance
    plan kept, and the knit graph it writes has the shares auto measured (its trace and
    relaxation are the ones written, not made again)."""
    out, report = plan_garment_cli("mitten", tmp_path, capsys, "--no-verify")
    assert report["params"]["time"] == "auto"
    auto = report["extra"]["time_auto"]
    assert auto["chosen"] == "distance" and [t["time"] for t in auto["tried"]] == [
        "harmonic", "distance"]
    es, kept = report["extra"]["edge_stats"], auto["tried"][1]
    assert es["course"]["within_10pct"] == pytest.approx(kept["course_within_10pct"], abs=1e-12)
    assert es["wale"]["within_10pct"] == pytest.approx(kept["wale_within_10pct"], abs=1e-12)
    assert min(kept["course_within_10pct"], kept["wale_within_10pct"]) >= 0.9
    names = [s["name"] for s in report["stages"]]
    assert names.count("solve s2") == 2 and names.count("trace") == 1
    assert main(["check", str(out / "knitgraph.txt")]) == 0
