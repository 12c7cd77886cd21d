"""The worker against the real pieces: the .dat encoder, the machine session with its link
protocol and the bundled simulator (with its fault injection). The planning stage here encodes
a fixed knitout tube (``simulators.samples.tube_program``) instead of planning a mesh, so these
tests stay fast; the full planner runs in the demo tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from drivers.shima import encode_dat
from planner.knitout import parse_knitout
from planner.profile import MachineProfile
from simulators.faults import FaultPlan
from simulators.passes import course_count, split_passes
from simulators.samples import tube_program
from station.config import StationConfig
from station.jobs import JobState
from station.queue import JobQueue
from station.session_link import open_machine
from station.stages import InlinePlanRunner, PlanOutcome
from station.worker import Worker, WorkerOptions

S = JobState


def encode_sample_tube(request, progress):
    """Writes program.k and program.dat for a 10-course sample tube (real encoder)."""
    text = tube_program(width=6, courses=10)
    (request.folder / "program.k").write_text(text)
    program = parse_knitout(text)
    (request.folder / "program.dat").write_bytes(encode_dat(program, MachineProfile()))
    return PlanOutcome(artefacts={"program": "program.k", "dat": "program.dat"},
                       total_courses=course_count(split_passes(program)))


def run_worker(q: JobQueue, faults: FaultPlan | None = None, store: Path | None = None):
    cfg = StationConfig(data_root=q.data_root, sim_speed=0)
    worker = Worker(q, plan=encode_sample_tube, runner=InlinePlanRunner(),
                    connect=lambda: open_machine(cfg, sim_faults=faults, sim_store=store),
                    options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01,
                                          status_interval=0.0))
    return worker.run()


def test_two_jobs_knit_on_the_simulator_and_arrive_byte_identical(tmp_path, mesh):
    store = tmp_path / "machine-store"
    with JobQueue(tmp_path / "data") as q:
        a, b = q.add(mesh, name="a"), q.add(mesh, name="b", copies=2)
        summary = run_worker(q, store=store)
        assert summary.done == [a.id, b.id]
        for job in (a, b):
            j = q.get(job.id)
            assert j.state is S.DONE and j.last_course == j.total_courses > 0
            sent = (q.folder(j) / "program.dat").read_bytes()
            assert (store / f"job{j.id:05d}.dat").read_bytes() == sent
        assert q.get(b.id).copies_done == 2
        _, status = q.machine_status()
        assert status["link"]["simulated"] is True
        assert status["link"]["counters"]["frames_out"] > 0


def test_yarn_break_fails_the_job_at_its_course_pauses_and_resumes_from_it(tmp_path, mesh):
    with JobQueue(tmp_path / "data") as q:
        job = q.add(mesh)
        waiting = q.add(mesh, name="waiting")
        summary = run_worker(q, faults=FaultPlan(yarn_break_at=4))
        failed = q.get(job.id)
        assert summary.failed == [job.id] and failed.state is S.FAILED
        assert failed.last_course == 4 and "course 4" in failed.reason
        assert q.paused and "course 4" in q.pause_reason
        # the queue stopped behind the fault: waiting was planned ahead while job knitted, but
        # never went to the machine
        assert q.get(waiting.id).state is S.PLANNED
        assert S.TRANSFERRING not in [h.new for h in q.history(waiting.id)]
        q.retry(job.id, from_course=4)
        q.resume()
        summary = run_worker(q)
        assert summary.done == [job.id, waiting.id]
        done = q.get(job.id)
        assert done.last_course == done.total_courses
        assert "knitting from course 4" in [h.reason for h in q.history(job.id)]


@pytest.mark.parametrize(("fault", "words", "course"), [
    (FaultPlan(jam_at=5), "carriage jammed", 5),
    (FaultPlan(drop_stitch_at=6), "dropped stitch", 6),
    (FaultPlan(door_open_at=3), "safety door opened", 3),
    (FaultPlan(yarn_out="3:0.3"), "ran out of yarn", 6),  # 30 loops of 6 a course
])
def test_every_shop_fault_stops_the_job_with_its_course_and_reason(tmp_path, mesh, fault,
                                                                    words, course):
    with JobQueue(tmp_path / "data") as q:
        job = q.add(mesh)
        summary = run_worker(q, faults=fault)
        failed = q.get(job.id)
        assert summary.failed == [job.id] and failed.state is S.FAILED
        assert words in failed.reason and f"machine fault at course {course}" in failed.reason
        assert q.paused and f"from course {course}" in q.pause_reason
        q.retry(job.id, from_course=course)  # the course the machine reported
        q.resume()
        assert run_worker(q).done == [job.id]


def test_the_real_plan_stage_proves_the_decoded_dat_and_the_history_says_so(tmp_path):
    from planner.knitgraph import read_knitgraph
    from station.data import DEMO_MESH
    from station.stages import plan_job

    with JobQueue(tmp_path / "data") as q:
        job = q.add(DEMO_MESH, name="sleeve")
        cfg = StationConfig(data_root=q.data_root, sim_speed=0)
        worker = Worker(q, plan=plan_job, runner=InlinePlanRunner(),
                        connect=lambda: open_machine(cfg),
                        options=WorkerOptions(exit_when_empty=True, poll_seconds=0.01))
        assert worker.run().done == [job.id]
        graph = read_knitgraph(q.folder(job) / "knitgraph.txt")
        wales = sum(1 for v in range(graph.n) for u in set(graph.col_in[v]) if u >= 0)
        planned = [h.reason for h in q.history(job.id) if h.new is S.PLANNED][0]
        assert f"the decoded .dat proven on the virtual bed ({wales} wale" in planned
        assert q.get(job.id).stats["dat_wale_links"] == wales
