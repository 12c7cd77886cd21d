"""``knit-station queue|worker|demo|ui`` from the command line: output, exit codes, --help."""

from __future__ import annotations

import json

import pytest

from drivers.shima import decode_dat
from station import exit_codes
from station.cli import main
from station.config import StationConfig
from station.data import DEMO_MESH
from station.queue import JobQueue
from station.session_link import open_machine
from station.stages import InlinePlanRunner, plan_job
from station.worker import Worker, WorkerOptions


@pytest.fixture
def root(tmp_path):
    return tmp_path / "data"


def q(root, *args):
    return main(["queue", "--data-root", str(root), *args])


@pytest.mark.parametrize("argv", [["queue", "--help"], ["queue", "add", "--help"],
                                  ["worker", "--help"], ["demo", "--help"], ["ui", "--help"]])
def test_help_everywhere(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    assert "usage: knit-station" in capsys.readouterr().out


def test_queue_add_list_cancel_retry_pause_resume(root, mesh, capsys):
    assert q(root, "add", str(mesh), "--name", "sleeve", "--copies", "2", "--end", "1") == 0
    assert "queued job 1 sleeve" in capsys.readouterr().out
    assert q(root, "list", "--json") == 0
    data = json.loads(capsys.readouterr().out)
    [job] = data["jobs"]
    assert job["state"] == "queued" and job["copies"] == 2 and job["params"]["end"] == [1]
    assert q(root, "cancel", "1") == 0
    assert "cancelled" in capsys.readouterr().out
    assert q(root, "retry", "1") == 0
    assert q(root, "show", "1") == 0
    out = capsys.readouterr().out
    assert "queued -> cancelled" in out and "cancelled -> queued" in out
    assert q(root, "pause", "--reason", "yarn change") == 0
    assert q(root, "list") == 0
    assert "paused: yarn change" in capsys.readouterr().out
    assert q(root, "resume") == 0
    capsys.readouterr()
    assert q(root, "list", "--json") == 0
    assert json.loads(capsys.readouterr().out)["paused"] is False


@pytest.mark.parametrize("args, code, message", [
    (["add", "MESH", "--name", "../escape"], exit_codes.BAD_INPUT, "refused"),
    (["add", "nope.obj"], exit_codes.BAD_INPUT, "no such mesh"),
    (["cancel", "42"], exit_codes.BAD_INPUT, "no job 42"),
    (["retry", "1"], exit_codes.BAD_INPUT, "only failed, cancelled or interrupted"),
])
def test_queue_errors_are_one_line_with_their_exit_code(root, mesh, capsys, args, code,
                                                        message):
    q(root, "add", str(mesh))
    capsys.readouterr()
    args = [str(mesh) if a == "MESH" else a for a in args]
    assert q(root, *args) == code
    err = capsys.readouterr().err
    assert err.startswith("knit-station: error:") and message in err and err.count("\n") == 1


def test_bad_flag_is_usage_error(root):
    with pytest.raises(SystemExit) as info:
        q(root, "add")
    assert info.value.code == exit_codes.USAGE


def test_bad_config_names_the_key(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[machine]\nprot = 'x'\n")
    assert main(["queue", "--config", str(cfg), "list"]) == exit_codes.BAD_INPUT
    assert "unknown key 'machine.prot'" in capsys.readouterr().err


def test_worker_once_on_an_empty_queue(root, capsys):
    assert main(["worker", "--data-root", str(root), "--once"]) == exit_codes.OK
    assert "no more jobs" in capsys.readouterr().out


@pytest.mark.integration
def test_demo_plans_encodes_and_knits_the_bundled_sleeve(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quiet"]) == exit_codes.OK
    text = capsys.readouterr().out
    assert "knitted job 1 on the bundled simulator" in text and "stitches" in text
    folder = out / "jobs" / "00001-demo-sleeve"
    assert str(folder) in text
    for name in ("program.dat", "program.k", "forms.npz", "knitgraph.txt", "stripes.png"):
        assert (folder / name).is_file(), name
    program = decode_dat((folder / "program.dat").read_bytes())
    assert len(program.instructions) > 0
    assert (folder / "mesh.obj").read_bytes() == DEMO_MESH.read_bytes()
    # the demo used its own queue: its job is done there
    assert main(["queue", "--data-root", str(out), "list", "--json"]) == 0
    [job] = json.loads(capsys.readouterr().out)["jobs"]
    assert job["state"] == "done" and job["last_course"] == job["total_courses"] > 0


def test_worker_stops_cleanly_on_sigterm_with_exit_130(root, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from station.queue import JobQueue

    proc = subprocess.Popen([sys.executable, "-m", "station.cli", "worker", "--data-root",
                             str(root)], stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while not (root / "queue.sqlite3").exists() or JobQueue(root).machine_status() is None:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == exit_codes.INTERRUPTED
    assert "worker stopped (signal SIGTERM)" in out
    _, status = JobQueue(root).machine_status()
    assert status["stage"] == "stopped"


@pytest.mark.integration
def test_queued_auto_pair_job_is_planned_with_auto_pair_and_knits(root, capsys):
    assert q(root, "add", str(DEMO_MESH), "--name", "paired", "--auto-pair",
             "--pair-source", "s2") == 0
    capsys.readouterr()
    assert q(root, "list", "--json") == 0
    [job] = json.loads(capsys.readouterr().out)["jobs"]
    assert job["params"]["auto_pair"] is True and job["params"]["pair_source"] == "s2"
    seen = []

    def plan(request, progress):
        seen.append(request.params)
        return plan_job(request, progress)

    cfg = StationConfig(data_root=root, sim_speed=0)
    with JobQueue(root) as queue:
        worker = Worker(queue, plan=plan, runner=InlinePlanRunner(),
                        connect=lambda: open_machine(cfg),
                        options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01,
                                              status_interval=0.0))
        assert worker.run().done == [1]
        folder = queue.folder(queue.get(1))
    [params] = seen
    assert params.auto_pair and params.pair_source == "s2" and params.strategy == "s1"
    report = json.loads((folder / "report.json").read_text())
    pairs = report["extra"]["auto_pair"]
    assert pairs["source"] == "s2" and len(pairs["pairs"]) > 0  # the plan really auto-paired


@pytest.mark.parametrize("args, message", [
    (["--auto-pair", "--strategy", "s2"], "use it with --strategy s1"),
])
def test_queue_add_refuses_auto_pair_without_s1(root, mesh, capsys, args, message):
    assert q(root, "add", str(mesh), *args) == exit_codes.BAD_INPUT
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert q(root, "list", "--json") == 0
    assert json.loads(capsys.readouterr().out)["jobs"] == []  # nothing was queued


def test_queue_add_pair_source_must_be_known(root, mesh):
    with pytest.raises(SystemExit) as info:
        q(root, "add", str(mesh), "--auto-pair", "--pair-source", "magic")
    assert info.value.code == 2


def test_queue_add_keeps_the_time_function(root, mesh, capsys):
    assert q(root, "add", str(mesh), "--end", "1", "--time", "distance") == 0
    assert q(root, "add", "--garment", "sleeve", "--time", "distance") == 0
    assert q(root, "add", str(mesh), "--end", "1") == 0
    capsys.readouterr()
    assert q(root, "list", "--json") == 0
    times = [j["params"]["time"] for j in json.loads(capsys.readouterr().out)["jobs"]]
    assert times == ["distance", "distance", "auto"]  # auto: plan's default
    with pytest.raises(SystemExit) as info:
        q(root, "add", str(mesh), "--time", "fastest")
    assert info.value.code == 2
