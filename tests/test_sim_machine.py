"""The simulated machine without a link: file memory, validation, knitting, faults."""

from __future__ import annotations

import hashlib
import json
import struct

import pytest

from drivers.link.error_codes import ErrorCode as E
from planner.knitout.bed import VirtualBed
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile
from simulators.machine import CourseDone, JobDone, JobFault, Refused, SimulatedMachine
from simulators.passes import split_passes
from simulators.samples import tube_program


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def load(m: SimulatedMachine, name: str, data: bytes) -> None:
    m.begin_upload(name, len(data), sha(data))
    m.write_chunk(name, 0, data)
    m.commit(name, sha(data))


def run_to_end(m: SimulatedMachine, limit: int = 1000) -> list:
    events = []
    for _ in range(limit):
        events += m.tick()
        if m.state not in ("knitting",):
            break
    return events


def test_chunks_by_offset_keep_only_contiguous_bytes(tmp_path):
    m = SimulatedMachine(store=tmp_path)
    data = bytes(range(256)) * 40
    assert m.begin_upload("a.dat", len(data), sha(data)) == 0
    assert m.write_chunk("a.dat", 0, data[:1000]) == 1000
    assert m.write_chunk("a.dat", 3000, data[3000:4000]) == 1000  # ahead: not kept
    assert m.write_chunk("a.dat", 500, data[500:2000]) == 2000  # overlap: only the new part
    assert m.write_chunk("a.dat", 0, data[:100]) == 2000  # duplicate
    assert m.begin_upload("a.dat", len(data), sha(data)) == 2000  # resume point
    m.write_chunk("a.dat", 2000, data[2000:])
    assert m.verify("a.dat") == (len(data), sha(data))


def test_commit_is_idempotent_and_stores_identical_bytes(tmp_path):
    m = SimulatedMachine(store=tmp_path)
    data = tube_program(3, 2).encode()
    load(m, "t.k", data)
    assert m.commit("t.k", sha(data)) is False  # the repeat after a lost reply
    assert m.files.commit_log == [("t.k", sha(data))]
    assert (tmp_path / "t.k").read_bytes() == data
    assert m.state == "ready" and m.selected == "t.k"


def test_commit_refuses_a_mismatch_and_bad_names():
    m = SimulatedMachine()
    data = b";!knitout-2\n"
    m.begin_upload("x.k", len(data), sha(data))
    m.write_chunk("x.k", 0, data[:5])
    with pytest.raises(Refused) as info:
        m.commit("x.k", sha(data))
    assert info.value.code == E.VERIFY_MISMATCH and "5 of 12" in str(info.value)
    for name in ("", "../x", ".hidden", "a/b", "x" * 65):
        with pytest.raises(Refused) as info:
            m.begin_upload(name, 1, sha(b"x"))
        assert info.value.code == E.BAD_NAME
    with pytest.raises(Refused) as info:
        m.write_chunk("x.k", 10, b"abcdef")
    assert info.value.code == E.OFFSET_GAP
    with pytest.raises(Refused) as info:
        m.begin_upload("big", 10**9, sha(b""))
    assert info.value.code == E.TOO_LARGE


def dat_header(width: int, height: int, magic2: int = 1000) -> bytes:
    head = bytearray(0x600)
    struct.pack_into("<5H", head, 0, 0, 0, width - 1, height - 1, 1000)
    struct.pack_into("<H", head, 16, magic2)
    return bytes(head)


@pytest.mark.parametrize("data, code, words", [
    (b"\x00" * 100, E.BAD_HEADER, "shorter than"),
    (dat_header(120, 30, magic2=7), E.BAD_HEADER, "magic"),
    (dat_header(120, 30) + b"\x01", E.BAD_SIZE, "odd length"),
    (dat_header(110 + 600, 30), E.BAD_SIZE, "600 needles wide"),
    (b";!knitout-2\n\xff\xfe", E.BAD_HEADER, "UTF-8"),
])
def test_commit_refuses_a_file_that_is_no_program(data, code, words):
    m = SimulatedMachine()
    m.begin_upload("p", len(data), sha(data))
    m.write_chunk("p", 0, data)
    with pytest.raises(Refused) as info:
        m.commit("p", sha(data))
    assert info.value.code == code and words in str(info.value), str(info.value)
    assert "p" not in m.files.files and "p" not in m.files.partials
    assert m.state == "idle"


@pytest.mark.parametrize("data, code, words", [
    (b";!knitout-2\n;;Carriers: 1 2 11\n", E.OPTION_RANGE, "11"),
    (b";!knitout-2\n;;Carriers: 1 2\nx-stitch-number 500\n", E.OPTION_RANGE, "p:3: x-stitch"),
    (b";!knitout-2\nknit + f1 12\n", E.OPTION_RANGE, "carrier 12"),
    (b";!knitout-2\nfrobnicate f1\n", E.BAD_HEADER, "unknown opcode"),
])
def test_start_refuses_a_program_out_of_range(data, code, words):
    m = SimulatedMachine()
    load(m, "p", data)
    assert m.state == "ready"
    with pytest.raises(Refused) as info:
        m.start()
    assert info.value.code == code and words in str(info.value), str(info.value)
    assert m.state == "ready" and m.job is None


def test_knits_course_by_course_and_makes_the_beds_fabric(tmp_path):
    text = tube_program(4, 5)
    m = SimulatedMachine(fabric_out=tmp_path / "fabric.json")
    load(m, "t.k", text.encode())
    m.start()
    events = run_to_end(m)
    courses = [e for e in events if isinstance(e, CourseDone)]
    assert [e.course for e in courses] == list(range(1, 13))  # cast-on 2 + 5 × 2
    assert all(e.courses == 12 and e.carriers == ("3",) for e in courses)
    assert isinstance(events[-1], JobDone) and m.state == "finished"
    program = parse_knitout(text)
    expected = VirtualBed(MachineProfile()).run(program)
    assert m.fabric() == expected
    doc = json.loads((tmp_path / "fabric.json").read_text())
    assert len(doc["loops"]) == len(expected.loops)
    assert doc["loops"][9]["parents"] == list(expected.loops[9].parents)
    assert doc["passes"] == expected.passes == len(split_passes(program))


def test_yarn_break_faults_at_the_course_and_restart_from_it():
    m = SimulatedMachine(yarn_break_at=7)
    load(m, "t.k", tube_program(3, 6).encode())
    m.start()
    events = run_to_end(m)
    fault = events[-1]
    assert isinstance(fault, JobFault) and fault.code == E.YARN_BREAK and fault.course == 7
    assert "carrier 3" in fault.reason and m.state == "fault"
    assert m.status().course == 6 and m.status().fault_code == E.YARN_BREAK
    m.start(from_course=7)
    events = run_to_end(m)
    assert [e.course for e in events if isinstance(e, CourseDone)][0] == 7
    assert m.state == "finished"


def test_machine_rule_stops_the_job_naming_course_and_line():
    body = tube_program(3, 3).replace("releasehook 3\n", "releasehook 3\nrack 6\n", 1)
    m = SimulatedMachine()
    load(m, "t.k", body.encode())
    m.start()
    fault = run_to_end(m)[-1]
    assert isinstance(fault, JobFault) and fault.code == E.RACK_LIMIT
    # the hook lets go after the first (back, leftward) cast-on pass: the rack is in course 2
    assert fault.course == 2 and "rack" in fault.reason and "t.k:10:" in fault.reason


def test_speed_paces_passes_and_pause_holds():
    clock = Clock()
    m = SimulatedMachine(speed=10.0, clock=clock)
    load(m, "t.k", tube_program(2, 10).encode())
    m.start()
    clock.t = 0.35
    assert len(m.tick()) == 3  # 10 passes per second
    m.pause()
    clock.t = 5.0
    assert m.tick() == [] and m.status().course == 3
    m.resume()
    clock.t = 5.2
    assert [e.course for e in m.tick()] == [4, 5]


def test_job_control_refuses_wrong_states():
    m = SimulatedMachine()
    with pytest.raises(Refused) as info:
        m.start()
    assert info.value.code == E.NO_FILE and "upload" in str(info.value)
    with pytest.raises(Refused) as info:
        m.pause()
    assert info.value.code == E.WRONG_STATE
    load(m, "t.k", tube_program(2, 2).encode())
    with pytest.raises(Refused) as info:
        m.start(from_course=99)
    assert info.value.code == E.BAD_START_COURSE
    m.start()
    with pytest.raises(Refused):
        m.start()
    m.abort()
    assert m.state == "ready" and m.job is None


def test_reboot_loses_the_job_but_keeps_files_and_acked_bytes():
    m = SimulatedMachine()
    load(m, "t.k", tube_program(2, 2).encode())
    data = b"z" * 100
    m.begin_upload("part", 100, sha(data))
    m.write_chunk("part", 0, data[:40])
    m.start()
    m.reboot()
    assert m.state == "idle" and m.job is None and m.boots == 2
    assert "t.k" in m.files.files and m.begin_upload("part", 100, sha(data)) == 40


def test_a_dat_from_the_codec_knits_the_same_fabric_as_its_knitout():
    from drivers.shima import encode_dat

    program = parse_knitout(tube_program(4, 5))
    data = encode_dat(program)
    m = SimulatedMachine()
    load(m, "tube.dat", data)
    m.start()
    events = run_to_end(m)
    assert isinstance(events[-1], JobDone) and events[-1].courses == 12
    made = m.fabric()
    expected = VirtualBed(MachineProfile()).run(program)
    assert [(lp.kind, lp.parents, lp.carriers) for lp in made.loops] == \
        [(lp.kind, lp.parents, lp.carriers) for lp in expected.loops]
    assert made.drops and len(made.drops) == len(expected.drops)


def test_a_damaged_dat_is_refused_at_start_with_the_decoders_reason():
    from drivers.shima import encode_dat

    data = bytearray(encode_dat(parse_knitout(tube_program(3, 3))))
    data[0x600:0x604] = b"\x05\x00\x05\x00"  # runs of length 0: the pixel data no longer adds up
    m = SimulatedMachine()
    load(m, "bad.dat", bytes(data))
    with pytest.raises(Refused) as info:
        m.start()
    assert info.value.code in (E.BAD_RUN_LENGTH, E.BAD_SIZE) and "bad.dat" in str(info.value)


START = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\ninhook 3\ntuck - f4 3\ntuck - f2 3\n" \
        "releasehook 3\nknit + f2 3\nknit + f4 3\n"  # courses 1 and 2 (in leftward first)


@pytest.mark.parametrize("body, code, words", [
    ("knit + f2 5\n", E.NO_YARN, "carrier 5 is not in"),
    ("rack 1\nxfer f2 b2\n", E.TRANSFER_MISALIGNED, "not aligned"),
    ("rack 5\n", E.RACK_LIMIT, "beyond"),
    ("tuck + f2 3\ntuck + f4 3\nknit - f4 3\ntuck + f4 3\ntuck - f4 3\n", E.TOO_MANY_LOOPS,
     "loops on f4"),
    ("drop f2\n", E.LOOP_DROPPED, "ladder"),
    ("releasehook 3\n", E.MACHINE_RULE, "releasehook 3 without an 'inhook'"),
    ("knit + fs2 3\n", E.MACHINE_RULE, "slider"),
])
def test_each_machine_error_stops_the_job_with_course_and_reason(body, code, words):
    m = SimulatedMachine()
    load(m, "job.k", (START + body + "knit + f2 3\n").encode())
    m.start()
    events = run_to_end(m)
    fault = events[-1]
    assert isinstance(fault, JobFault), events
    assert fault.code == code and words in fault.reason and "job.k:" in fault.reason
    assert fault.course >= 3 and m.state == "fault"
    assert [e.course for e in events if isinstance(e, CourseDone)][:2] == [1, 2]
