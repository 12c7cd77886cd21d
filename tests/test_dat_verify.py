"""``drivers.shima.verify``: the .dat a machine gets is decoded, run on the virtual bed and
proven to knit its graph; ``send`` refuses a .dat the bed refuses before any byte is sent."""

from __future__ import annotations

import pytest
from material import KNITGRAPHS

from drivers.shima import encode_dat
from drivers.shima.verify import DatCheckError, verify_dat
from planner.knitgraph import read_knitgraph
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile
from planner.schedule import schedule_knitgraph
from planner.schedule.fidelity import prove_fidelity
from simulators.server import start_simulator
from station.cli import main

PROFILE = MachineProfile()
STACKED = (";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\ninhook 3\n" + "tuck - f2 3\n" * 3
           + "releasehook 3\nouthook 3\n")


@pytest.fixture(scope="module")
def sock():
    graph = read_knitgraph(KNITGRAPHS / "sock-cut.txt")
    program = schedule_knitgraph(graph, PROFILE).program
    return graph, program, encode_dat(program, PROFILE)


def test_the_proof_holds_on_the_decoded_dat_with_the_knitouts_figures(sock):
    graph, program, data = sock
    verdict = verify_dat(data, PROFILE, graph=graph, knitout=program)
    direct = prove_fidelity(graph, program, PROFILE)
    assert verdict.proven and verdict.loops > graph.n
    assert (verdict.wale_links, verdict.course_links) == (direct.wale_links, direct.course_links)


def test_a_graph_the_dat_does_not_knit_fails_the_proof_naming_the_node(sock):
    graph, program, data = sock
    other = read_knitgraph(KNITGRAPHS / "sock-cut.txt")
    v = next(v for v in range(other.n) if any(u >= 0 for u in other.col_in[v]))
    other.col_in[v][:] = -1  # the graph says node v has no wale parent; the fabric has one
    with pytest.raises(DatCheckError, match=rf"does not knit the graph: .*node {v}: wale links"):
        verify_dat(data, PROFILE, graph=other, knitout=program)


def test_a_dat_of_another_program_is_named_as_such(sock):
    graph, program, _ = sock
    elbow = schedule_knitgraph(read_knitgraph(KNITGRAPHS / "elbow.txt"), PROFILE).program
    with pytest.raises(DatCheckError, match="needle operations, its knitout has .*not that"):
        verify_dat(encode_dat(elbow, PROFILE), PROFILE, graph=graph, knitout=program)


def test_bed_rule_and_undecodable_bytes_are_one_line_errors():
    data = encode_dat(parse_knitout(STACKED), PROFILE)
    with pytest.raises(DatCheckError, match="virtual bed refuses it: .*3 loops on .*at most 2"):
        verify_dat(data, PROFILE, name="stacked.dat")
    with pytest.raises(DatCheckError, match="junk.dat: does not decode"):
        verify_dat(b"\x00" * 4000, PROFILE, name="junk.dat")


def test_send_refuses_a_dat_the_bed_refuses_before_sending_a_byte(tmp_path, capsys):
    path = tmp_path / "stacked.dat"
    path.write_bytes(encode_dat(parse_knitout(STACKED), PROFILE))
    with start_simulator(kind="knitsim") as h:
        assert main(["send", str(path), "--port", h.url]) == 3
        err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
        assert len(err) == 1 and "virtual bed refuses it" in err[0]
        assert h.device.bytes_in == 0  # no connection was even opened
        assert main(["send", str(path), "--port", h.url, "--no-verify"]) == 0
        assert "sent unverified" in capsys.readouterr().err
        assert "stacked.dat" in h.machine.files.files
