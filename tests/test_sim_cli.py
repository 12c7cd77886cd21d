"""``knit-sim`` as a process: prints its address, serves a session, stops cleanly on SIGTERM."""

from __future__ import annotations

import json
import sys
import time

import pytest
from simproc import launch, stop

from drivers.session import KnitProgress, MachineSession, RetryPolicy, open_port
from simulators.cli import main
from simulators.samples import tube_program


def run_job(url: str, data: bytes) -> list:
    events: list = []
    session = MachineSession(open_port(url), on_event=events.append, port=url,
                             retry=RetryPolicy(attempts=3, first_delay=0.05), timeout=3.0)
    with session:
        session.connect()
        session.upload("t.k", data)
        session.start()
        session.wait_finished(timeout=30)
    return events


@pytest.mark.integration
def test_tcp_simulator_process_stores_and_writes_the_fabric(tmp_path):
    fabric = tmp_path / "fabric.json"
    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(tmp_path), "--speed", "0",
                       "--fabric", str(fabric), "--corrupt", "0.001", "--seed", "3")
    try:
        assert url.startswith("socket://127.0.0.1:")
        data = tube_program(4, 5).encode()
        events = run_job(url, data)
        assert [e.course for e in events if isinstance(e, KnitProgress)] == list(range(1, 13))
        assert (tmp_path / "t.k").read_bytes() == data
        doc = json.loads(fabric.read_text())
        assert len(doc["loops"]) == 48 and doc["passes"] == 13
    finally:
        assert stop(proc) == 0


@pytest.mark.integration
@pytest.mark.skipif(sys.platform == "win32", reason="no ptys on Windows")
def test_serial_simulator_process_prints_a_pty(tmp_path):
    proc, path = launch("--serial", "--speed", "0", "--store", str(tmp_path))
    try:
        assert path.startswith("/dev/")
        data = tube_program(3, 3).encode()
        run_job(path, data)
        assert (tmp_path / "t.k").read_bytes() == data
    finally:
        assert stop(proc) == 0


def test_bad_flags_and_fault_files_are_one_line_errors(tmp_path, capsys):
    assert main(["--tcp", "127.0.0.1:0", "--corrupt", "2"]) == 3
    assert "corrupt = 2.0 must be a rate" in capsys.readouterr().err
    assert main(["--tcp", "127.0.0.1:0", "--faults", str(tmp_path / "none.toml")]) == 3
    assert "cannot read fault file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["--tcp", "localhost"])
    assert info.value.code == 2
    with pytest.raises(SystemExit):
        main(["--speed", "3"])  # neither --serial nor --tcp
    t0 = time.monotonic()
    assert main(["--tcp", "127.0.0.1:1", "--speed", "-1"]) == 3
    assert time.monotonic() - t0 < 1
