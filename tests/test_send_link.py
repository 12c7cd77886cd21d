"""``knit-station send`` over TCP to a ``knit-sim`` process that cuts the connection every
20 kB, corrupts and loses bytes, and sends malformed frames: one ``send`` finishes, the file is
byte-identical on the machine, and the goodput and retries are printed."""

from __future__ import annotations

import re

import pytest
from simproc import launch, stop

from simulators.samples import tube_program
from station.cli import main

pytestmark = pytest.mark.integration


@pytest.fixture
def big(tmp_path):
    path = tmp_path / "big.k"
    path.write_text(tube_program(6, 14000))  # about 2 MB of knitout
    return path


def test_more_cuts_than_the_old_budget_in_one_send(tmp_path, capsys):
    """The quick version (in-process machine, where a reconnect costs milliseconds): 75 cuts,
    more than the 64 link losses an upload used to survive in all."""
    from simulators.faults import FaultPlan
    from simulators.server import start_simulator

    prog = tmp_path / "p.k"
    prog.write_text(tube_program(6, 5000))  # about 740 kB
    with start_simulator(kind="knitsim", store=tmp_path / "store",
                         faults=FaultPlan(disconnect_every=10000)) as h:
        assert main(["send", str(prog), "--port", h.url]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "store" / "p.k").read_bytes() == prog.read_bytes()
    assert int(re.search(r", (\d+) resumes", out).group(1)) > 64


def test_an_upload_that_moves_nothing_gives_up_with_a_clear_reason(tmp_path, capsys):
    from simulators.faults import FaultPlan
    from simulators.server import start_simulator

    prog = tmp_path / "p.k"
    prog.write_text(tube_program(6, 2000))
    with start_simulator(kind="knitsim", faults=FaultPlan(disconnect_every=3000)) as h:
        assert main(["send", str(prog), "--port", h.url]) == 4
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "made no progress over 16 connections in a row" in err[0]
    assert "the line is too poor to use" in err[0]


@pytest.mark.slow
def test_two_megabytes_with_a_cut_every_20_kB_in_one_send(tmp_path, big, capsys):
    store = tmp_path / "store"
    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(store),
                       "--disconnect-every", "20000", "--corrupt", "0.001", "--drop", "0.001",
                       "--seed", "5")
    try:
        assert main(["send", str(big), "--port", url]) == 0
        out = capsys.readouterr().out
    finally:
        assert stop(proc) == 0
    assert (store / "big.k").read_bytes() == big.read_bytes()
    resumes = int(re.search(r", (\d+) resumes", out).group(1))
    assert resumes > 64  # more link losses than the old budget allowed in all
    assert re.search(r"goodput \d+\.\d kB/s", out)


def test_malformed_frames_from_the_machine_are_counted_and_resynchronised(tmp_path, capsys):
    prog = tmp_path / "p.k"
    prog.write_text(tube_program(6, 3000))  # about 300 kB
    store = tmp_path / "store"
    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(store),
                       "--bad-frames-every", "40000")
    try:
        assert main(["send", str(prog), "--port", url]) == 0
        out = capsys.readouterr().out
    finally:
        assert stop(proc) == 0
    assert (store / "p.k").read_bytes() == prog.read_bytes()
    malformed = int(re.search(r"(\d+) malformed frames", out).group(1))
    resyncs = int(re.search(r"(\d+) resyncs", out).group(1))
    assert malformed >= 10 and resyncs >= 1
