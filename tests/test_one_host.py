"""One host per machine, over TCP to a ``knit-sim`` process: a second host gets read-only
status and a clear *busy* refusal (who holds it, since when), never the machine — a 1 MB send
of the holder survives it — until the holder says goodbye, falls silent for the dead-link time,
or is taken over with ``--take-over``. A token-protected machine refuses a HELLO without it;
a listener beyond loopback needs ``--allow-remote`` and a token."""

from __future__ import annotations

import threading
import time

import pytest
from simproc import launch, stop

from drivers.session import MachineSession, open_port
from drivers.session.errors import DeviceError
from simulators.cli import main as sim_main
from simulators.samples import tube_program
from simulators.server import start_simulator
from station.cli import main

pytestmark = pytest.mark.integration


def session(url: str, host: str, **kw) -> MachineSession:
    return MachineSession(open_port(url), port=url, host_id=host, token=kw.pop("token", ""),
                          **kw)


@pytest.fixture
def sim(tmp_path):
    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(tmp_path / "store"))
    yield url
    assert stop(proc) == 0


@pytest.fixture
def program(tmp_path):
    path = tmp_path / "p.k"
    path.write_text(tube_program(6, 7000))  # about 1 MB
    return path


def test_a_second_host_gets_status_and_busy_while_the_holder_sends(sim, tmp_path, program,
                                                                  capsys, monkeypatch):
    data = program.read_bytes()
    holder = session(sim, "station-a")
    holder.connect()
    result: list = []
    upload = threading.Thread(target=lambda: result.append(holder.upload("big.k", data)))
    upload.start()
    monkeypatch.setenv("KNIT_STATION_HOST", "station-b")
    small = tmp_path / "small.k"
    small.write_text(tube_program(2, 2))
    statuses = refusals = 0
    while upload.is_alive():
        assert main(["machine", "status", "--port", sim]) == 0  # read-only: allowed
        statuses += "machine   SWG091N2" in capsys.readouterr().out
        assert main(["send", str(small), "--port", sim]) == 4
        err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
        err = "\n".join(err) + "\n"
        assert err.count("\n") == 1 and "busy" in err
        assert "held by knit-station pid" in err and "(host station-a) since" in err
        assert "--take-over" in err
        refusals += 1
    upload.join()
    assert result and result[0].size == len(data) and statuses >= 1 and refusals >= 1
    assert (tmp_path / "store" / "big.k").read_bytes() == data
    holder.close()  # BYE gives the machine up: the other host may now use it
    assert main(["send", str(program), "--port", sim, "--name", "b.k"]) == 0


def test_take_over_from_a_crashed_holder(sim, program, capsys, monkeypatch):
    crashed = session(sim, "station-a")
    crashed.connect()  # holds the machine and then never speaks again (no BYE)
    monkeypatch.setenv("KNIT_STATION_HOST", "station-b")
    assert main(["send", str(program), "--port", sim]) == 4
    assert "held by" in capsys.readouterr().err
    assert main(["send", str(program), "--port", sim, "--take-over"]) == 0
    capsys.readouterr()
    taker = session(sim, "station-b", take_over=True)
    taker.connect()  # takes it again (the CLI's BYE had given it up) and holds it
    with pytest.raises(DeviceError, match=r"held by .*\(host station-b\)"):
        crashed.upload("a.k", b";!knitout-2\n")  # it reconnects and finds itself refused
    crashed._drop_link()
    taker.close()


def test_a_silent_holder_loses_the_machine_after_the_dead_link_time(tmp_path):
    with start_simulator(kind="tcp", dead_after=0.5) as h:
        silent = session(h.url, "station-a")
        silent.connect()
        other = session(h.url, "station-b")
        other.connect()
        with pytest.raises(DeviceError, match="busy"):
            other.start("x.dat")
        other.close()
        time.sleep(0.7)
        other = session(h.url, "station-b")
        other.connect()
        other.upload("t.k", tube_program(3, 3).encode())  # the machine is station-b's now
        other.close()
        silent._drop_link()


def test_a_token_machine_refuses_a_hello_without_its_token(tmp_path, program, capsys,
                                                          monkeypatch):
    token = tmp_path / "token"
    token.write_text("s3cret-42\n")
    proc, url = launch("--tcp", "127.0.0.1:0", "--token-file", str(token))
    try:
        monkeypatch.delenv("KNIT_STATION_TOKEN", raising=False)
        assert main(["machine", "status", "--port", url]) == 4
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "shared token" in err
        assert main(["send", str(program), "--port", url, "--token-file", str(token)]) == 0
        monkeypatch.setenv("KNIT_STATION_TOKEN", "wrong")
        assert main(["machine", "status", "--port", url]) == 4
        monkeypatch.setenv("KNIT_STATION_TOKEN", "s3cret-42")
        assert main(["machine", "status", "--port", url]) == 0
    finally:
        assert stop(proc) == 0


def test_listening_beyond_loopback_needs_allow_remote_and_a_token(tmp_path, capsys):
    assert sim_main(["--tcp", "0.0.0.0:0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "every interface" in err and "--allow-remote" in err
    assert sim_main(["--tcp", "0.0.0.0:0", "--allow-remote"]) == 2
    assert "needs --token-file" in capsys.readouterr().err
    token = tmp_path / "token"
    token.write_text("t0k\n")
    proc, url = launch("--tcp", "0.0.0.0:0", "--allow-remote", "--token-file", str(token))
    try:
        local = url.replace("0.0.0.0", "127.0.0.1")
        with session(local, "remote-host", token="t0k") as s:
            assert s.connect().model == "SWG091N2"
    finally:
        assert stop(proc) == 0


def test_a_worker_finding_the_machine_held_elsewhere_keeps_the_job_and_pauses(tmp_path, sim):
    from worker_proc import S, planned_job

    cfg = planned_job(tmp_path, courses=4)
    holder = session(sim, "station-a")
    holder.connect()
    try:
        main(["worker", "--config", str(cfg), "--port", sim, "--once"])
        from station.queue import JobQueue

        with JobQueue(tmp_path / "data") as q:
            job = q.get(1)
            assert job.state is S.PLANNED and "not sent" in job.reason
            assert "(host station-a)" in job.reason
            assert q.paused and "once the machine is free" in q.pause_reason
    finally:
        holder.close()
