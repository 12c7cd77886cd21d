"""kill -9 of a real ``knit-station worker`` knitting on an external ``knit-sim`` (TCP): the
restarted worker asks the machine and does what the machine's report says — done when it
finished, follows it when it still knits, interrupted at the course of its fault, "machine
state unknown" when it cannot be reached — and nothing is knitted twice (the simulator's
journal is the independent record of every run)."""

from __future__ import annotations

import time

import pytest
from simproc import launch, stop
from worker_proc import S, journal, kill_9_when, planned_job, start_worker

from station.cli import main
from station.queue import JobQueue

pytestmark = pytest.mark.integration


def knitting_at(course: int):
    return lambda job: job.state is S.KNITTING and job.last_course >= course


def machine_state(url: str, capsys) -> dict:
    import json

    assert main(["machine", "status", "--json", "--port", url]) == 0
    return json.loads(capsys.readouterr().out)


def test_machine_finished_while_the_worker_was_dead_is_done_not_knitted_again(tmp_path, capsys):
    cfg = planned_job(tmp_path, courses=30)  # 62 courses at 60 passes/s: about a second
    log = tmp_path / "journal.jsonl"
    sim, url = launch("--tcp", "127.0.0.1:0", "--speed", "60", "--journal", str(log))
    try:
        kill_9_when(start_worker(cfg, url), tmp_path / "data", knitting_at(3))
        deadline = time.monotonic() + 20
        while machine_state(url, capsys)["state"] != "finished":
            assert time.monotonic() < deadline
            time.sleep(0.1)
        assert main(["worker", "--config", str(cfg), "--port", url, "--once"]) == 0
        with JobQueue(tmp_path / "data") as q:
            job = q.get(1)
            assert job.state is S.DONE and not q.paused
            assert job.last_course == 62 and job.stats["courses"] == 62
            assert "the machine finished job00001.dat (62 courses)" in job.reason
        runs = journal(log)
        assert [r["event"] for r in runs] == ["start", "finished"]  # knitted once
    finally:
        assert stop(sim) == 0


def test_still_knitting_is_followed_to_the_end(tmp_path):
    cfg = planned_job(tmp_path, courses=60)  # 122 courses at 40 passes/s: about 3 s
    log = tmp_path / "journal.jsonl"
    sim, url = launch("--tcp", "127.0.0.1:0", "--speed", "40", "--journal", str(log))
    try:
        kill_9_when(start_worker(cfg, url), tmp_path / "data", knitting_at(3))
        assert main(["worker", "--config", str(cfg), "--port", url, "--once"]) == 0
        with JobQueue(tmp_path / "data") as q:
            job = q.get(1)
            assert job.state is S.DONE and job.last_course == 122
            assert any("the machine is knitting job00001.dat" in e.message and
                       "following it" in e.message for e in q.logs())
        assert [r["event"] for r in journal(log)] == ["start", "finished"]
    finally:
        assert stop(sim) == 0


def test_a_fault_while_the_worker_was_dead_interrupts_at_the_machines_course(tmp_path):
    cfg = planned_job(tmp_path, courses=30)
    log = tmp_path / "journal.jsonl"
    sim, url = launch("--tcp", "127.0.0.1:0", "--speed", "60", "--journal", str(log),
                      "--yarn-break-at", "40")
    try:
        kill_9_when(start_worker(cfg, url), tmp_path / "data", knitting_at(3))
        deadline = time.monotonic() + 20
        while not any(r["event"] == "fault" for r in journal(log)):
            assert time.monotonic() < deadline
            time.sleep(0.05)
        assert main(["worker", "--config", str(cfg), "--port", url, "--once"]) == 0
        with JobQueue(tmp_path / "data") as q:
            job = q.get(1)
            assert job.state is S.INTERRUPTED and q.paused
            assert "interrupted at course 40 as the machine reports" in job.reason
            assert "yarn break" in job.reason and job.last_course == 39
        assert [r["event"] for r in journal(log)] == ["start", "fault"]
    finally:
        assert stop(sim) == 0


def test_machine_unreachable_interrupts_with_state_unknown_and_no_course(tmp_path):
    cfg = planned_job(tmp_path, courses=60)
    sim, url = launch("--tcp", "127.0.0.1:0", "--speed", "40")
    try:
        kill_9_when(start_worker(cfg, url), tmp_path / "data", knitting_at(3))
    finally:
        assert stop(sim) == 0
    main(["worker", "--config", str(cfg), "--port", url, "--once"])
    with JobQueue(tmp_path / "data") as q:
        job = q.get(1)
        assert job.state is S.INTERRUPTED and q.paused
        assert "machine state unknown" in job.reason
        assert "at course" not in job.reason and "--from-course" not in job.reason
