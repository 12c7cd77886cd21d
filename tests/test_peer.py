"""The peer oracle (issue 11): every program the project writes is accepted by an independent
model of the SWG091N2 (``knitout-interpreter`` + ``virtual-knitting-machine``, pinned in the
test extra) with no error and no hook or long-float warning, and the project's own virtual bed
refuses what the peer refuses, naming the same line.

The peer takes about 0.4 ms per instruction with Python 3.11's protocol checks cached
(``planner.knitout.protocol_checks``; 1 ms without), so the default run takes every program
but the 24 random tubes on every profile and finish (marked slow: 28 s)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from material import DATA, KNITGRAPHS, MESHES
from test_schedule_random import random_tube

from planner.knitgraph import read_knitgraph
from planner.knitout import knitout_text
from planner.knitout.bed import BedError, VirtualBed
from planner.knitout.peer import PeerVerdict, adapt_for_peer, peer_check
from planner.knitout.reader import parse_knitout
from planner.pipeline import PlanParams, plan_mesh
from planner.profile import MachineProfile
from planner.schedule import generators as gen
from planner.schedule import schedule_knitgraph
from simulators.samples import tube_program

HEAD = ";!knitout-2\n;;Machine: SWG091N2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n"


def assert_clean(verdict: PeerVerdict, what: str) -> None:
    """0 errors, and no warning at all (hook, long float or any other)."""
    assert verdict.ok, f"{what}: {verdict.summary()}"
    assert verdict.hook_or_float_warnings == (), f"{what}: {verdict.summary()}"
    assert verdict.warnings == (), f"{what}: {[w.text() for w in verdict.warnings[:5]]}"
    assert verdict.passes and verdict.passes > 0


def check_scheduled(graph, profile=None, finish="bind-off", what=""):
    profile = profile or MachineProfile()
    result = schedule_knitgraph(graph, profile, finish=finish)
    VirtualBed(profile).run(result.program)  # our own bed accepts it
    assert_clean(peer_check(knitout_text(result.program), profile), what or finish)
    return result


# -- the helper itself -----------------------------------------------------------------------

def test_peer_reproduces_the_issue_failure_and_our_bed_names_the_same_line():
    # the shape of every program before issue 11: inhook, then a rightward first pass
    body = "x-stitch-number 5\ninhook 1\ntuck + f258 1\ntuck + f262 1\n"
    text = HEAD + ";;Yarn-1: main\n" + body
    verdict = peer_check(text)
    assert not verdict.ok
    err = verdict.errors[0]
    assert err.line == 7 and err.kind == "ValueError" and "leftward" in err.message
    assert verdict.adapted == 2  # the x- line and the Yarn header became comments
    with pytest.raises(BedError) as info:
        VirtualBed(MachineProfile()).run(parse_knitout(text))
    assert info.value.line == 7 and info.value.rule == "hook"


def test_adapting_keeps_every_line_number():
    text = HEAD + ";;Yarn-1: main\n;;Yarn-2: 30-2 red\nx-speed-number 0\ninhook 1\n"
    adapted, changed = adapt_for_peer(text)
    assert changed == 2
    assert len(adapted.splitlines()) == len(text.splitlines())
    assert ";;Yarn-2: 30-2 red" in adapted and ";Yarn-1: main" in adapted


# small programs the bed and the peer must judge alike: (body, refused?)
AGREE = [
    ("inhook 3\ntuck - f20 3\ntuck - f18 3\nreleasehook 3\ntuck + f22 3\nouthook 3\n"
     "drop f18\ndrop f20\ndrop f22\n", False),
    ("inhook 3\ntuck + f20 3\n", True),  # first pass rightward
    ("inhook 3\ntuck - f20 3\ntuck + f22 3\n", True),  # right of the first stitch, hooked
    ("inhook 3\ntuck - f20 3\ntuck + b21 3\n", True),  # a back needle at its slot
    ("inhook 3\ntuck - f20 3\nreleasehook 3\ntuck + f45 3\nouthook 3\ndrop f20\ndrop f45\n",
     True),  # a 25-needle float
    ("inhook 3\ntuck - f20 3\nreleasehook 3\ntuck + f40 3\nouthook 3\ndrop f20\ndrop f40\n",
     False),  # 20: the limit
    ("inhook 3\ntuck - f20 3\nreleasehook 3\nouthook 3\ninhook 3\ntuck - f90 3\n"
     "releasehook 3\nouthook 3\ndrop f20\ndrop f90\n", True),  # one strand per carrier
    ("inhook 3\ntuck - f20 3\nreleasehook 3\nouthook 3\ninhook 4\ntuck - f90 4\n"
     "releasehook 4\nouthook 4\ndrop f20\ndrop f90\n", False),
]


@pytest.mark.parametrize("body, refused", AGREE)
def test_bed_refuses_what_the_peer_refuses(body, refused):
    text = HEAD + body
    verdict = peer_check(text)
    peer_refuses = not verdict.ok or bool(verdict.hook_or_float_warnings)
    try:
        VirtualBed(MachineProfile()).run(parse_knitout(text))
        bed_line = None
    except BedError as exc:
        assert exc.rule in ("hook", "float"), exc
        bed_line = exc.line
    assert peer_refuses == refused, verdict.summary()
    assert (bed_line is not None) == refused
    if refused:
        issue = verdict.errors[0] if verdict.errors else verdict.hook_or_float_warnings[0]
        assert issue.line == bed_line, (issue.text(), bed_line)


def test_the_simulators_sample_tube_passes():
    assert_clean(peer_check(tube_program(6, 4)), "tube_program")


# -- every program the suite produces --------------------------------------------------------

@pytest.mark.parametrize("name", sorted(gen.SAMPLES))
def test_generated_graphs(name):
    check_scheduled(gen.SAMPLES[name](), what=name)


@pytest.mark.parametrize("name", ["tube", "split", "lone-start"])
def test_generated_graphs_with_waste_yarn(name):
    check_scheduled(gen.SAMPLES[name](), finish="waste", what=f"{name} waste")


@pytest.mark.parametrize("name", sorted(gen.SAMPLES))
def test_every_generated_graph_with_waste_yarn(name):
    check_scheduled(gen.SAMPLES[name](), finish="waste", what=f"{name} waste")


@pytest.mark.parametrize("path", [KNITGRAPHS / "sock-cut.txt", DATA / "schedule-sock-p035.txt"],
                         ids=lambda p: p.stem)
def test_bundled_knit_graphs(path):
    check_scheduled(read_knitgraph(path), what=path.stem)


@pytest.mark.parametrize("name", ["elbow", "schedule-bunny-tips", "schedule-cactus-p040",
                                  "schedule-cactus-p045", "schedule-cactus-p050"])
@pytest.mark.parametrize("finish", ["bind-off", "waste"])
def test_large_bundled_knit_graphs(name, finish):
    path = KNITGRAPHS / f"{name}.txt" if name == "elbow" else DATA / f"{name}.txt"
    check_scheduled(read_knitgraph(path), finish=finish, what=f"{name} {finish}")


@pytest.mark.parametrize("seed", range(0, 24, 6))
def test_random_scheduler_cases(seed):
    check_scheduled(random_tube(seed), what=f"random tube {seed}")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(24))
def test_random_scheduler_cases_every_profile_and_finish(seed):
    g = random_tube(seed)
    for profile in (MachineProfile(), MachineProfile(rack_limit=2, sliders=False),
                    MachineProfile(rack_limit=1, sliders=False)):
        for finish in ("bind-off", "waste"):
            check_scheduled(g, profile, finish, f"seed {seed} {finish} rack {profile.rack_limit}")


# each bundled mesh planned as ``plan`` does: report.json records the peer's verdict
MESH_PLANS = {
    "cylinder-27x10": PlanParams(start=(0,), end=(1,), course_height=0.5, wale_width=0.5,
                                 render=False),
    "curved-cylinder-9x6": PlanParams(start=(0,), end=(1,), course_height=0.5,
                                      wale_width=0.5, render=False),
}
SLOW_MESH_PLANS = {
    "hemisphere-bff": PlanParams(start=(0,), end_tips=True, course_height=0.08,
                                 wale_width=0.08, strategy="s2", render=False),
    "hemisphere-7x32": PlanParams(start=(0,), end=(1,), course_height=0.11, wale_width=0.11,
                                  strategy="s2", render=False),
    "misc-cactus": PlanParams(start=(0,), end=(1, 2), course_height=0.45, wale_width=0.45,
                              strategy="s2", render=False),
}


def plan_and_check(name, params, tmp_path):
    res = plan_mesh(MESHES / f"{name}.obj", params, tmp_path)
    report = json.loads((tmp_path / "report.json").read_text())
    peer = report["extra"]["peer_check"]
    assert peer["ok"] and peer["hook_or_float_warnings"] == 0 and peer["warning_counts"] == {}, \
        peer["summary"]
    assert peer["versions"] == {"knitout-interpreter": "0.1.8",
                                "virtual-knitting-machine": "0.0.31"}
    assert peer["passes"] > 0  # it ran to the end (it groups passes its own way: not ours)
    assert res.program.nodes > 20


@pytest.mark.parametrize("name", sorted(MESH_PLANS))
def test_bundled_meshes_planned(name, tmp_path):
    plan_and_check(name, MESH_PLANS[name], tmp_path)


@pytest.mark.parametrize("name", sorted(SLOW_MESH_PLANS))
def test_bundled_meshes_planned_slow(name, tmp_path):
    plan_and_check(name, SLOW_MESH_PLANS[name], tmp_path)


def test_report_says_the_peer_was_skipped_when_it_is_not_installed(tmp_path, monkeypatch):
    import planner.knitout.peer as peer

    monkeypatch.setattr(peer, "peer_available", lambda: False)
    plan_mesh(MESHES / "cylinder-27x10.obj", MESH_PLANS["cylinder-27x10"], tmp_path)
    report = json.loads((tmp_path / "report.json").read_text())
    assert "peer_check" not in report["extra"]
    assert "not installed" in report["skipped"]["peer_check"]
    assert (tmp_path / "program.k").exists()  # the plan itself is unaffected


def test_no_verify_skips_the_peer_and_says_so(tmp_path):
    """``plan --no-verify`` skips every check of program.k, the peer's too (its seconds are
    the largest of the three), and report.json says why."""
    from station.cli import main

    assert main(["plan", str(MESHES / "cylinder-27x10.obj"), "--start", "0", "--end", "1",
                 "--course-height", "0.5", "--wale-width", "0.5", "--no-render",
                 "--no-verify", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["skipped"]["peer_check"] == "--no-verify"
    assert "peer_check" not in report["extra"]
    assert "peer_check" not in [s["name"] for s in report["stages"]]
    assert report["extra"]["verify"] == {"skipped": "--no-verify"}
    assert (tmp_path / "program.k").stat().st_size > 0


@pytest.mark.integration
def test_the_demo_program_passes_the_peer(tmp_path):
    """``knit-station demo`` in a real child process: its program.k and its report.json."""
    proc = subprocess.run([sys.executable, "-m", "station.cli", "demo", "--out", str(tmp_path),
                           "--quiet"], capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (job,) = sorted((tmp_path / "jobs").iterdir())
    assert_clean(peer_check((job / "program.k").read_text()), "demo")
    peer = json.loads((job / "report.json").read_text())["extra"]["peer_check"]
    assert peer["ok"] and peer["hook_or_float_warnings"] == 0, peer["summary"]
