"""``knit-station send`` and ``knit-station machine`` against an in-process simulator."""

from __future__ import annotations

import json

import pytest

from simulators.faults import FaultPlan
from simulators.samples import tube_program
from simulators.server import start_simulator
from station.cli import main


@pytest.fixture
def program(tmp_path):
    path = tmp_path / "tube.k"
    path.write_text(tube_program(4, 6))
    return path


@pytest.fixture
def sim(tmp_path):
    handles = []

    def make(**kw):
        handle = start_simulator(kind="knitsim", store=tmp_path / "store", **kw)
        handles.append(handle)
        return handle

    yield make
    for h in handles:
        h.stop()


def test_send_exits_0_once_the_machine_confirmed_the_file(sim, program, tmp_path, capsys):
    h = sim(faults=FaultPlan(disconnect_every=1500, disconnects=1))
    assert main(["send", str(program), "--port", h.url, "--name", "sock.k"]) == 0
    out, err = capsys.readouterr()
    data = program.read_bytes()
    assert out.startswith(f"committed sock.k: {len(data)} bytes, sha256 ")
    assert "goodput " in out and "kB/s" in out and ", 1 resumes, 0 resyncs" in out
    assert "upload" in err and "100%" in err
    assert (tmp_path / "store" / "sock.k").read_bytes() == data
    assert main(["machine", "status", "--port", h.url]) == 0
    out, _ = capsys.readouterr()
    assert "state     ready" in out and "file      sock.k" in out and "SWG091N2" in out
    assert "retransmits" in out


def test_send_and_start_knits_and_reports_a_fault_with_exit_4(sim, program, capsys):
    h = sim()
    assert main(["send", str(program), "--port", h.url, "--start"]) == 0
    assert "knitted tube.k: 14 courses" in capsys.readouterr().out
    h2 = sim(faults=FaultPlan(yarn_break_at=5))
    assert main(["send", str(program), "--port", h2.url, "--start"]) == 4
    err = capsys.readouterr().err
    assert "stopped at course 5" in err and "yarn break" in err
    assert err.count("knit-station: error:") == 1


def test_send_exit_3_for_a_file_that_cannot_be_read_or_is_refused(sim, tmp_path, capsys):
    h = sim()
    assert main(["send", str(tmp_path / "missing.dat"), "--port", h.url]) == 3
    assert "cannot read the file to send" in capsys.readouterr().err
    junk = tmp_path / "junk.dat"
    junk.write_bytes(b"\x00" * 4000)
    assert main(["send", str(junk), "--port", h.url]) == 3  # refused here, nothing sent
    err = capsys.readouterr().err
    assert "junk.dat: does not decode" in err and err.count("error:") == 1
    assert not h.machine.files.partials and not h.machine.files.files
    assert main(["send", str(junk), "--port", h.url, "--no-verify"]) == 3
    err = capsys.readouterr().err
    assert "sent unverified (--no-verify)" in err
    assert "refused the commit of junk.dat" in err and "magic" in err
    assert not (tmp_path / "store" / "junk.dat").exists()


def test_send_exit_4_when_no_machine_answers(program, capsys):
    assert main(["send", str(program), "--port", "knitsim://nobody", "--retries", "1"]) == 4
    err = capsys.readouterr().err
    assert "knitsim://nobody is gone: 2 connection attempts failed" in err
    assert "no in-process device named 'nobody'" in err


def test_send_exit_4_on_a_version_mismatch_with_one_line(sim, program, capsys):
    h = sim(version=(2, 0))
    assert main(["send", str(program), "--port", h.url]) == 4
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "protocol 2.0" in err[0] and "1.1" in err[0]


def test_bad_port_and_bad_arguments(program, capsys):
    assert main(["send", str(program), "--port", "usb://xyz"]) == 3
    assert "expected usb://VID:PID" in capsys.readouterr().err
    assert main(["send", str(program), "--port", "knitsim://x", "--retries", "-1"]) == 3


def test_machine_job_control(sim, tmp_path, capsys):
    h = sim(speed=20.0)
    path = tmp_path / "long.k"
    path.write_text(tube_program(4, 60))  # 122 courses: several seconds at 20 passes/s
    assert main(["send", str(path), "--port", h.url]) == 0
    assert main(["machine", "start", "--port", h.url]) == 0
    assert "started long.k" in capsys.readouterr().out
    assert main(["machine", "pause", "--port", h.url]) == 0
    assert "machine is paused" in capsys.readouterr().out
    assert main(["machine", "pause", "--port", h.url]) == 4
    assert "cannot pause while the machine is paused" in capsys.readouterr().err
    assert main(["machine", "resume", "--port", h.url]) == 0
    assert main(["machine", "pause", "--port", h.url]) == 0
    capsys.readouterr()
    assert main(["machine", "status", "--json", "--port", h.url]) == 0
    course = json.loads(capsys.readouterr().out)["course"]
    assert main(["machine", "abort", "--port", h.url]) == 0
    assert "machine is ready" in capsys.readouterr().out
    # the needles hold what the aborted job left: it goes on from the next course
    assert main(["machine", "start", "--port", h.url, "--from-course", str(course + 1),
                 "--wait"]) == 0
    assert "knitted long.k: 122 courses" in capsys.readouterr().out


def test_machine_ports_lists_what_the_os_reports(monkeypatch, capsys):
    from types import SimpleNamespace

    from station.commands import machine

    fake = [SimpleNamespace(device="/dev/ttyUSB0", description="CP2102 USB to UART",
                            hwid="USB VID:PID=10C4:EA60", vid=0x10C4, pid=0xEA60,
                            serial_number="0001")]
    monkeypatch.setattr(machine, "_os_ports", lambda: fake)
    assert main(["machine", "ports"]) == 0
    assert capsys.readouterr().out == "/dev/ttyUSB0\tCP2102 USB to UART [10c4:ea60]\n"
    monkeypatch.setattr(machine, "_os_ports", lambda: [])
    assert main(["machine", "ports"]) == 0
    assert "no serial ports found" in capsys.readouterr().out
