"""The stick from the command line, each a real ``knit-station`` child process: ``export FILE``
and ``export JOB``, the bad input that exits 3 with one line and writes nothing, a real
``knit-station worker --port folder://DIR`` process, ``queue knitted`` and ``queue show``."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from worker_proc import ROOT, planned_job

from drivers.shima import encode_dat
from planner.knitout.reader import parse_knitout
from simulators.samples import tube_program
from station.jobs import JobState
from station.queue import JobQueue
from station.stick.manifest import MANIFEST

S = JobState


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "station.cli", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def dat(tmp_path) -> Path:
    path = tmp_path / "Tube Sample.dat"
    path.write_bytes(encode_dat(parse_knitout(tube_program(width=6, courses=10))))
    return path


def one_line_error(proc: subprocess.CompletedProcess, code: int, text: str) -> None:
    assert proc.returncode == code, proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("knit-station: error:")]
    assert len(errors) == 1 and text in errors[0], proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == errors[0]


def test_export_a_file_prints_path_size_and_hash(tmp_path, dat):
    stick = tmp_path / "stick"
    stick.mkdir()
    proc = cli("export", dat, "--drive", stick, "--any-folder")
    assert proc.returncode == 0, proc.stderr
    data = dat.read_bytes()
    import hashlib

    assert (stick / "Tube_Sample.dat").read_bytes() == data
    assert f"as {stick / 'Tube_Sample.dat'}: {len(data)} bytes, sha256 " \
           f"{hashlib.sha256(data).hexdigest()}" in proc.stdout
    assert "the stick can be pulled" in proc.stdout
    doc = json.loads((stick / MANIFEST).read_text())
    assert [f["name"] for f in doc["files"]] == ["Tube_Sample.dat"]
    clash = cli("export", dat, "--drive", stick, "--any-folder", "--name", "x1")
    assert clash.returncode == 0 and (stick / "x1.dat").is_file()
    (stick / "x2.dat").write_bytes(b"not ours")
    one_line_error(cli("export", dat, "--drive", stick, "--any-folder", "--name", "x2.dat"), 3,
                   "another --name or pass --replace")
    assert (stick / "x2.dat").read_bytes() == b"not ours"
    assert cli("export", dat, "--drive", stick, "--any-folder", "--name", "x2.dat",
               "--replace").returncode == 0
    assert (stick / "x2.dat").read_bytes() == data


@pytest.mark.parametrize("case, text", [
    ("missing", "does not exist; insert the stick"),
    ("not-mounted", "is not on a mounted drive"),
    ("separator", "cannot hold path separators"),
    ("not-dat", "give a job id or a .dat file"),
    ("no-job", "no job 7 in"),
])
def test_bad_input_is_one_line_exit_3_and_nothing_written(tmp_path, dat, case, text):
    stick = tmp_path / "stick"
    stick.mkdir()
    args = {"missing": (dat, "--drive", tmp_path / "nope", "--any-folder"),
            "not-mounted": (dat, "--drive", stick),
            "separator": (dat, "--drive", stick, "--any-folder", "--name", "a/b.dat"),
            "not-dat": (tmp_path / "x.k", "--drive", stick, "--any-folder"),
            "no-job": ("7", "--drive", stick, "--any-folder", "--data-root", tmp_path / "d")}
    if case == "not-mounted" and subprocess.run(["findmnt", "-T", str(stick), "-n", "-o",
                                                 "TARGET"], capture_output=True,
                                                text=True).stdout.strip() not in ("/", ""):
        pytest.skip("the temporary folder is on a mounted drive here")
    one_line_error(cli("export", *args[case]), 3, text)
    assert list(stick.iterdir()) == []


def test_worker_process_exports_then_the_operator_marks_it_knitted(tmp_path):
    cfg = planned_job(tmp_path, courses=10)
    stick = tmp_path / "stick"
    stick.mkdir()
    proc = cli("worker", "--config", cfg, "--port", f"folder://{stick}", "--once")
    assert proc.returncode == 0, proc.stderr
    assert "1 exported to the stick" in proc.stdout
    with JobQueue(tmp_path / "data") as q:
        job = q.get(1)
        assert job.state is S.EXPORTED
        assert (stick / "tube-1.dat").read_bytes() == (q.folder(job) / "program.dat").read_bytes()
    show = cli("queue", "--config", cfg, "show", "1")
    assert re.search(rf"planned -> exported +exported as tube-1.dat to {re.escape(str(stick))}"
                     r" at \d{4}-\d\d-\d\dT", show.stdout), show.stdout
    one_line_error(cli("queue", "--config", cfg, "knitted", "2"), 3, "no job 2 in")
    done = cli("queue", "--config", cfg, "knitted", "1", "--note", "row 3 checked")
    assert done.returncode == 0 and "done" in done.stdout and "row 3 checked" in done.stdout
    one_line_error(cli("queue", "--config", cfg, "knitted", "1"), 3, "not exported")


def test_export_job_moves_a_planned_job_and_refuses_one_not_planned(tmp_path, mesh):
    cfg = planned_job(tmp_path, courses=10)
    stick = tmp_path / "stick"
    stick.mkdir()
    with JobQueue(tmp_path / "data") as q:
        queued = q.add(mesh, name="later")
    one_line_error(cli("export", str(queued.id), "--drive", stick, "--any-folder", "--config",
                       cfg), 3, "is queued and has no planned .dat yet")
    assert list(stick.iterdir()) == []
    proc = cli("export", "1", "--drive", stick, "--any-folder", "--name", "TUBE", "--config",
               cfg)
    assert proc.returncode == 0, proc.stderr
    assert f"exported job 1 tube (exported) as {stick / 'TUBE.dat'}" in proc.stdout
    with JobQueue(tmp_path / "data") as q:
        assert q.get(1).state is S.EXPORTED and "TUBE.dat" in q.get(1).reason
    again = cli("queue", "--config", cfg, "retry", "1")  # export it again: planned
    assert again.returncode == 0 and " planned " in again.stdout, again.stderr


def test_worker_process_without_the_stick_pauses_with_the_reason(tmp_path):
    cfg = planned_job(tmp_path, courses=10)
    stick = tmp_path / "stick"  # not inserted
    proc = cli("worker", "--config", cfg, "--port", f"folder://{stick}", "--once")
    # the job waits for the operator: a script must not read this as success
    assert proc.returncode == 4, proc.stderr
    assert "queue paused: job 1 tube: not exported:" in proc.stdout
    assert "does not exist; insert the stick" in proc.stdout
    with JobQueue(tmp_path / "data") as q:
        assert q.get(1).state is S.PLANNED and q.paused
    assert not stick.exists()


def test_machine_status_on_a_stick_port_lists_what_stations_wrote(tmp_path, dat):
    stick = tmp_path / "stick"
    stick.mkdir()
    assert cli("export", dat, "--drive", stick, "--any-folder").returncode == 0
    status = cli("machine", "status", "--port", f"folder://{stick}", "--json")
    assert status.returncode == 0, status.stderr
    doc = json.loads(status.stdout)
    assert doc["state"] == "stick mounted"
    assert [f["name"] for f in doc["stick"]["files"]] == [p.name for p in stick.glob("*.dat")]
    text = cli("machine", "status", "--port", f"folder://{stick}")
    assert "programs  1 written by knit stations" in text.stdout
    one_line_error(cli("machine", "pause", "--port", f"folder://{stick}"), 3,
                   "a USB stick is not a link to the machine")
    gone = cli("machine", "status", "--port", f"folder://{tmp_path / 'pulled'}", "--json")
    assert gone.returncode == 4 and json.loads(gone.stdout)["state"] == "no stick"
