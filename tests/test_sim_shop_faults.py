"""The simulator can tell: a resume from course N knits only from N on the needles the stopped
job left (a wrong resume course shows in the fabric), and the shop-floor faults — yarn break,
jam (needs a clear), dropped stitch (a ladder), yarn out, door open — stop the job with their
code and course, from the fault plan and from ``knit-sim`` flags over TCP."""

from __future__ import annotations

import pytest
from simproc import launch, stop
from test_sim_machine import load, run_to_end

from drivers.link.error_codes import ErrorCode as E
from simulators.faults import FaultPlan, faults_from_dict
from simulators.machine import JobFault, Refused, SimulatedMachine
from simulators.samples import tube_program
from station.cli import main

TUBE = tube_program(3, 6).encode()  # 14 courses of 3 loops (one bed each)


def machine(**faults) -> SimulatedMachine:
    m = SimulatedMachine()
    m.shop = FaultPlan(**faults).shop_faults()
    load(m, "t.k", TUBE)
    return m


def clean_loops() -> int:
    m = machine()
    m.start()
    run_to_end(m)
    return len(m.fabric().loops)


def fault_of(events) -> JobFault:
    assert isinstance(events[-1], JobFault)
    return events[-1]


@pytest.mark.parametrize(("resume", "extra_courses"), [(7, 0), (5, 2), (9, -2)])
def test_the_resume_course_shows_in_the_fabric(resume, extra_courses):
    m = machine(yarn_break_at=7)
    m.start()
    f = fault_of(run_to_end(m))
    assert (f.code, f.course) == (E.YARN_BREAK, 7)
    m.start(from_course=resume)
    run_to_end(m)
    assert m.state == "finished" or extra_courses < 0
    # the right course knits every course once; too early knits some twice, too late skips
    assert len(m.fabric().loops) == clean_loops() + 3 * extra_courses  # 3 loops a course


def test_a_jam_needs_an_operator_clear_before_the_job_goes_on():
    m = machine(jam_at=4)
    m.start()
    f = fault_of(run_to_end(m))
    assert (f.code, f.course) == (E.JAM, 4) and "machine clear" in f.reason
    with pytest.raises(Refused, match="jammed; clear it first") as err:
        m.start(from_course=4)
    assert err.value.code == E.JAM
    m.clear()
    m.start(from_course=4)
    run_to_end(m)
    assert m.state == "finished" and len(m.fabric().loops) == clean_loops()


def test_a_dropped_stitch_leaves_a_ladder_in_the_fabric():
    m = machine(drop_stitch_at=6)
    m.start()
    f = fault_of(run_to_end(m))
    assert (f.code, f.course) == (E.LOOP_DROPPED, 6)
    m.start(from_course=6)
    run_to_end(m)
    fabric = m.fabric()
    assert m.state == "finished" and len(fabric.drops) > 0
    orphans = [lp for lp in fabric.loops if lp.kind == "knit" and not lp.parents]
    assert len(orphans) == 1  # the ladder: a knit loop pulled through nothing


def test_yarn_out_after_the_metres_and_door_open_at_their_courses():
    m = machine(yarn_out="3:0.2")  # 200 mm = 20 loops: gone after course 7 (21 loops)
    m.start()
    f = fault_of(run_to_end(m))
    assert f.code == E.YARN_OUT and f.course == 8 and "carrier 3" in f.reason
    assert m.status().course == 7
    m.start(from_course=f.course)
    run_to_end(m)
    assert m.state == "finished" and len(m.fabric().loops) == clean_loops()
    m = machine(door_open_at=9)
    m.start()
    f = fault_of(run_to_end(m))
    assert (f.code, f.course) == (E.DOOR_OPEN, 9) and m.status().course == 8


def test_fault_plan_keys_are_checked():
    plan = faults_from_dict({"jam_at": 3, "yarn_out": "2:10", "door-open-at": 5})
    assert plan.shop_faults().yarn_out_carrier == "2"
    with pytest.raises(Exception, match="CARRIER:METRES"):
        faults_from_dict({"yarn_out": "10 metres"})


@pytest.mark.integration
def test_a_jam_over_tcp_is_reported_refused_cleared_and_resumed(tmp_path, capsys):
    prog = tmp_path / "t.k"
    prog.write_bytes(TUBE)
    proc, url = launch("--tcp", "127.0.0.1:0", "--speed", "0", "--jam-at", "4")
    try:
        assert main(["send", str(prog), "--port", url, "--start"]) == 4
        err = capsys.readouterr().err
        assert "stopped at course 4" in err and "carriage jammed" in err
        assert main(["machine", "start", "--port", url, "--from-course", "4"]) == 4
        assert "jammed; clear it first" in capsys.readouterr().err
        assert main(["machine", "clear", "--port", url]) == 0
        assert main(["machine", "start", "--port", url, "--from-course", "4", "--wait"]) == 0
        assert "knitted t.k: 14 courses" in capsys.readouterr().out
    finally:
        assert stop(proc) == 0
