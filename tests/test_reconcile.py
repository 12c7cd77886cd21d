"""``station.reconcile.decide``: every machine report a restarted worker can get, for every
state a dead worker can leave a job in on the machine."""

from __future__ import annotations

import pytest

from drivers.session.records import MachineStatus
from station.jobs import JobState
from station.reconcile import decide, program_name

S = JobState
DIGEST = "ab" * 32


@pytest.fixture
def job(q, mesh):
    return q.add(mesh, name="sock")


def at(q, job, state):
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        job = q.transition(job.id, s, "as a dead worker left it")
        if s is state:
            return job
    raise AssertionError(state)


def report(job, state, *, course=3, courses=20, file=None, sha=DIGEST, fault=0, fault_course=0,
           reason=""):
    return MachineStatus(state=state, file=program_name(job) if file is None else file,
                         course=course, courses=courses, pass_=2 * course, carriers=("3",),
                         upload_offset=0, fault_code=fault, fault_reason=reason,
                         fault_course=fault_course, sha256=sha)


def test_unreachable_machine_interrupts_without_a_course(q, job):
    v = decide(at(q, job, S.KNITTING), None, DIGEST, unreachable="connection refused")
    assert v.action == "interrupted" and v.course is None
    assert "machine state unknown" in v.reason and "connection refused" in v.reason
    assert "course" not in v.reason


@pytest.mark.parametrize("state", ["knitting", "paused"])
@pytest.mark.parametrize("held", [S.READY, S.KNITTING])
def test_a_running_program_of_this_job_is_followed(q, job, state, held):
    v = decide(at(q, job, held), report(job, state, course=7), DIGEST)
    assert (v.action, v.course, v.courses) == ("follow", 7, 20)


def test_finished_is_done_with_the_machines_figures(q, job):
    v = decide(at(q, job, S.KNITTING), report(job, "finished", course=20), DIGEST)
    assert (v.action, v.course, v.courses) == ("done", 20, 20)


def test_a_fault_interrupts_at_the_course_the_machine_names(q, job):
    rep = report(job, "fault", course=4, fault=0x0406, fault_course=5, reason="yarn break")
    v = decide(at(q, job, S.KNITTING), rep, DIGEST)
    assert v.action == "interrupted" and v.course == 4
    assert "interrupted at course 5" in v.reason and "--from-course 5" in v.reason
    assert "yarn break" in v.reason


@pytest.mark.parametrize("machine", [
    dict(file="other.dat"),  # another program
    dict(sha="cd" * 32),  # same name, other content (an older plan)
    dict(state="ready", course=0, courses=0),  # ours, loaded, nothing running (aborted)
])
def test_a_knitting_job_the_machine_does_not_account_for_is_interrupted(q, job, machine):
    state = machine.pop("state", "finished")
    v = decide(at(q, job, S.KNITTING), report(job, state, **machine), DIGEST)
    assert v.action == "interrupted" and v.course is None
    assert "machine state unknown" in v.reason and "course 3" not in v.reason


@pytest.mark.parametrize("held", [S.TRANSFERRING, S.READY])
def test_a_job_being_sent_is_sent_again_when_the_machine_knits_nothing_of_it(q, job, held):
    v = decide(at(q, job, held), report(job, "ready", course=0, courses=0), DIGEST)
    assert v.action == "resend"
    other = decide(at(q, q.add(q.folder(job) / job.mesh, name="b"), held),
                   report(job, "knitting", file="job99999.dat"), DIGEST)
    assert other.action == "resend"


def test_finished_while_transferring_is_an_earlier_copy_so_it_is_sent_again(q, job):
    v = decide(at(q, job, S.TRANSFERRING), report(job, "finished", course=20), DIGEST)
    assert v.action == "resend"
