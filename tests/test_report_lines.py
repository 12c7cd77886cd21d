"""``station.tui.report_lines``: the job detail view's lines for a plan's report.json, read
from a report ``plan`` wrote (so the keys are the real ones) and from older, thinner ones."""

from __future__ import annotations

import json

import pytest
from material import MESHES

from station.cli import main
from station.tui.report_lines import report_lines


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    assert main(["plan", str(MESHES / "cylinder-27x10.obj"), "--start", "0", "--end", "1",
                 "--course-height", "0.5", "--wale-width", "0.5", "--no-render",
                 "--out", str(out)]) == 0
    return json.loads((out / "report.json").read_text())


def test_a_written_report_gives_each_fact_once(planned):
    lines = report_lines(planned)
    stats = planned["extra"]["edge_stats"]
    assert lines[0] == (f"even stitches  {100 * stats['within_10pct']:.1f} % of edges within "
                        f"10 % (course {100 * stats['course']['within_10pct']:.1f} %, wale "
                        f"{100 * stats['wale']['within_10pct']:.1f} %)")
    tried = planned["extra"]["time_auto"]["tried"][0]
    assert lines[1] == (f"time function  harmonic (auto: harmonic "
                        f"{100 * tried['course_within_10pct']:.1f} % / "
                        f"{100 * tried['wale_within_10pct']:.1f} %)")
    assert lines[2] == "knit check     knittable, 0 helices, 0 dead ends"
    assert lines[3] == "peer check     " + planned["extra"]["peer_check"]["summary"]
    assert len(lines) == 4


def test_a_refused_graph_and_a_skipped_peer_are_said(planned):
    report = json.loads(json.dumps(planned))
    report["extra"]["check"].update(ok=False, helices=[[1, 2]], dead_ends=[5, 9, 11])
    del report["extra"]["peer_check"]
    report["skipped"] = {"peer_check": "--no-verify"}
    lines = report_lines(report)
    assert "knit check     NOT knittable, 1 helices, 3 dead ends" in lines
    assert lines[-1] == "peer check     skipped: --no-verify"


def test_an_older_report_shows_what_it_has_and_guesses_nothing():
    assert report_lines({}) == []
    old = {"params": {"strategy": "s1"}, "extra": {"edge_stats": {"within_10pct": 0.5}}}
    assert report_lines(old) == ["even stitches  50.0 % of edges within 10 % (course -, "
                                 "wale -)"]
    assert report_lines({"params": {"time": "distance"}}) == ["time function  distance"]


@pytest.mark.parametrize("report, want", [
    ({"extra": []}, []),
    ({"extra": {"edge_stats": [1, 2]}}, []),
    ({"extra": {"time_auto": {"chosen": "distance", "tried": 3}}}, ["time function  distance"]),
    ({"extra": {"check": {"ok": "yes", "helices": 2}}},
     ["knit check     NOT knittable, 0 helices, 0 dead ends"]),
    ({"extra": {"edge_stats": {"within_10pct": "x", "course": 5}}},
     ["even stitches  - of edges within 10 % (course -, wale -)"]),
    ({"params": [], "skipped": "no"}, []),
    ({"extra": {"time_auto": {"chosen": 7, "tried": [None]}}}, []),
])
def test_a_foreign_report_shows_what_is_sound_and_never_raises(report, want):
    """A hand-edited or foreign report.json: wrong kinds count as missing (the detail view
    must open whatever the file holds)."""
    assert report_lines(report) == want
