"""Empty or degenerate knit graphs are refused (exit 3) with the cause named, never written
as a success: the ``plan`` command in a child process, and the check on small graphs."""

from __future__ import annotations

import json
import subprocess
import sys

from material import MESHES

from planner.knitgraph.check import check_knitgraph
from planner.knitgraph.degenerate import degenerate_cause
from planner.schedule.generators import GraphMaker


def _plan(tmp_path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "station.cli", "plan", *args, "--no-render",
                           "--out", str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=300)


def test_s1_end_tips_on_a_cap_is_refused_with_the_cause(tmp_path):
    # S1 places no singular face: the cap's wale form is flat, the graph empty (was exit 0)
    out = _plan(tmp_path, str(MESHES / "hemisphere-bff.obj"), "--start", "0", "--end-tips",
                "--course-height", "0.03", "--wale-width", "0.03", "--strategy", "s1")
    assert out.returncode == 3, out.stdout + out.stderr
    err = out.stderr.strip().splitlines()[-1]
    assert "the knit graph is empty" in err and "--auto-pair or --strategy s2" in err, err
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["extra"]["check"]["ok"] is False
    assert "empty" in report["extra"]["check"]["degenerate"]
    assert not (tmp_path / "out" / "program.k").exists()


def test_periods_coarser_than_the_mesh_are_refused(tmp_path):
    out = _plan(tmp_path, str(MESHES / "misc-cactus.obj"), "--start", "0", "--end", "1,2",
                "--course-height", "4", "--wale-width", "4", "--strategy", "s2")
    assert out.returncode == 3, out.stdout + out.stderr
    err = out.stderr.strip().splitlines()[-1]
    assert "no row has 3 stitches" in err and "too coarse" in err, err


def test_a_single_course_and_tiny_rows_are_degenerate():
    gm = GraphMaker()
    gm.row(8, 0.0, closed=True)
    one = gm.graph()
    assert "no wale links" in degenerate_cause(one)
    assert not check_knitgraph(one).ok
    gm = GraphMaker()
    a, b = gm.row(2, 0.0, closed=True), gm.row(2, 1.0, closed=True)
    gm.connect(a, b)
    assert "longest has 2" in check_knitgraph(gm.graph()).degenerate
    gm = GraphMaker()
    a, b = gm.row(3, 0.0, closed=True), gm.row(3, 1.0, closed=True)
    gm.connect(a, b)
    assert check_knitgraph(gm.graph()).ok
