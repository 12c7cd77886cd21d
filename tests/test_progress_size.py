"""Progress in a log stays short (at most one line per stage per second, each stage's last
report kept); periods that do not fit a mesh get a warning that names the likely --scale."""

from __future__ import annotations

import io

from planner.mesh.generate import cylinder
from planner.mesh.size import period_warnings, size_facts
from planner.progress import StderrProgress


def test_a_log_gets_one_line_per_short_stage_and_each_stages_last_report():
    out = io.StringIO()
    p = StderrProgress(out, live=False)
    for c in range(1, 123):
        p("knit", c / 122, f"course {c} of 122")
    p("done", 1.0, "finished")
    p.flush()
    lines = out.getvalue().splitlines()
    assert len(lines) == 2  # the whole knit stage took well under a second
    assert lines[0].endswith("course 122 of 122") and lines[1].endswith("finished")


def test_a_terminal_gets_every_report():
    out = io.StringIO()
    p = StderrProgress(out, live=True)
    for c in range(5):
        p("knit", None, f"course {c}")
    assert len(out.getvalue().splitlines()) == 5


def test_a_long_stage_reports_about_once_a_second():
    out = io.StringIO()
    p = StderrProgress(out, live=False, interval=0.0)  # every report is "a second later"
    for c in range(3):
        p("plan", None, f"step {c}")
    assert len(out.getvalue().splitlines()) == 3


def test_a_tiny_mesh_at_a_millimetre_period_gets_told_about_scale():
    tube = cylinder(radius=3.0, height=6.0)  # a 6 mm tube: drawn in cm, read as mm
    (warning,) = period_warnings(tube, 4.0, 4.0)
    assert "smallest extent (5.71 mm)" in warning and "--scale 10?" in warning  # 10-gon
    warnings = period_warnings(tube, 4.0, 4.0, rows=2)
    assert len(warnings) == 2 and "2 rows (fewer than 3)" in warnings[1]
    assert period_warnings(cylinder(radius=30.0, height=60.0), 4.0, 4.0, rows=15) == []


def test_size_facts_of_a_tube():
    facts = size_facts(cylinder(27, 10, radius=1.0, height=6.0))
    assert facts["bbox"]["size"][2] == 6.0
    assert 0.95 * 2 * 3.14159 * 6 < facts["area"] < 2 * 3.14159 * 6  # polygon under circle
