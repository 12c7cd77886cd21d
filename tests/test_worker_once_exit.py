"""``knit-station worker --once`` tells a script whether the jobs are done: a pause this run
made (the machine unreachable) exits 4 with the reason; a pause the operator set before exits
0 and runs nothing."""

from __future__ import annotations

import socket

from worker_proc import planned_job

from station.cli import main
from station.jobs import JobState
from station.queue import JobQueue

S = JobState


def closed_port() -> str:
    """A loopback TCP port nobody listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"socket://127.0.0.1:{s.getsockname()[1]}"


def test_an_unreachable_machine_pauses_and_exits_4(tmp_path, capsys):
    cfg = planned_job(tmp_path, courses=4)
    assert main(["worker", "--config", str(cfg), "--port", closed_port(), "--once"]) == 4
    out = capsys.readouterr().out
    assert "queue paused: cannot reach the machine" in out
    with JobQueue(tmp_path / "data") as q:
        assert q.paused and q.get(1).state is S.PLANNED  # nothing lost: it waits


def test_a_queue_the_operator_paused_exits_0_and_runs_nothing(tmp_path, capsys):
    cfg = planned_job(tmp_path, courses=4)
    assert main(["queue", "--config", str(cfg), "pause", "--reason", "yarn change"]) == 0
    assert main(["worker", "--config", str(cfg), "--port", closed_port(), "--once"]) == 0
    assert "queue paused: yarn change" in capsys.readouterr().out
    with JobQueue(tmp_path / "data") as q:
        assert q.get(1).state is S.PLANNED
