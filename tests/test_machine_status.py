"""``knit-station machine status [--json]`` against a ``knit-sim`` process over TCP, in every
state in which the machine has a file loaded (the text form once crashed on all of them)."""

from __future__ import annotations

import hashlib
import json
import time

import pytest
from simproc import launch, stop

from simulators.samples import tube_program
from station.cli import main

pytestmark = pytest.mark.integration


def status(url: str, capsys) -> dict:
    assert main(["machine", "status", "--json", "--port", url]) == 0
    return json.loads(capsys.readouterr().out)


def text_status(url: str, capsys) -> str:
    assert main(["machine", "status", "--port", url]) == 0
    return capsys.readouterr().out


def wait_for(url: str, capsys, state: str, limit: float = 20.0) -> dict:
    deadline = time.monotonic() + limit
    while True:
        doc = status(url, capsys)
        if doc["state"] == state or time.monotonic() > deadline:
            return doc
        time.sleep(0.1)


def test_status_in_every_loaded_state_text_and_json(tmp_path, capsys):
    prog = tmp_path / "long.k"
    prog.write_text(tube_program(4, 40))  # 82 courses at 40 passes/s: about 2 s
    digest = hashlib.sha256(prog.read_bytes()).hexdigest()
    proc, url = launch("--tcp", "127.0.0.1:0", "--speed", "40", "--store", str(tmp_path / "s"))
    try:
        assert main(["send", str(prog), "--port", url]) == 0
        capsys.readouterr()
        doc = status(url, capsys)
        assert (doc["state"], doc["file"], doc["sha256"]) == ("ready", "long.k", digest)
        assert doc["machine"]["model"] == "SWG091N2" and doc["fault"] is None
        assert main(["machine", "start", "--port", url]) == 0
        capsys.readouterr()
        doc = status(url, capsys)
        assert doc["state"] == "knitting" and doc["courses"] == 82 and 0 <= doc["course"] < 82
        out = text_status(url, capsys)
        assert "state     knitting" in out and f"sha256 {digest}" in out
        assert "of 82" in out
        assert main(["machine", "pause", "--port", url]) == 0
        capsys.readouterr()
        paused = status(url, capsys)
        assert paused["state"] == "paused"
        assert "state     paused" in text_status(url, capsys)
        assert main(["machine", "resume", "--port", url]) == 0
        capsys.readouterr()
        done = wait_for(url, capsys, "finished")
        assert (done["state"], done["course"], done["courses"]) == ("finished", 82, 82)
        assert done["course"] >= paused["course"]
        assert "state     finished" in text_status(url, capsys)
    finally:
        assert stop(proc) == 0


def test_status_of_a_fault_names_code_course_and_reason(tmp_path, capsys):
    prog = tmp_path / "tube.k"
    prog.write_text(tube_program(4, 6))
    proc, url = launch("--tcp", "127.0.0.1:0", "--speed", "0", "--yarn-break-at", "5")
    try:
        assert main(["send", str(prog), "--port", url, "--start"]) == 4
        capsys.readouterr()
        doc = status(url, capsys)
        assert doc["state"] == "fault" and doc["course"] == 4
        assert doc["fault"]["code"] == 0x0406 and doc["fault"]["course"] == 5
        assert "yarn break" in doc["fault"]["reason"]
        out = text_status(url, capsys)
        assert "state     fault" in out and "course 5)" in out and "yarn break" in out
    finally:
        assert stop(proc) == 0
