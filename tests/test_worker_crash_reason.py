"""A worker that dies of an unexpected error (a bug, an OS refusal such as "bad value(s) in
fds_to_keep") says why in the log and releases its job, instead of "worker stopped:" with
nothing after it and the job left "planning (worker N)" for good."""

from __future__ import annotations

import pytest
from test_worker_flow import ScriptedLink, recorded_plan

from station.jobs import JobState
from station.worker import Worker, WorkerOptions

S = JobState


class BrokenRunner:
    """A plan runner that cannot start its child (what the UI's worker hit)."""

    def run(self, stage, request, progress, should_stop):
        raise ValueError("bad value(s) in fds_to_keep")


def test_a_crashed_worker_logs_why_and_its_job_is_interrupted_not_held(q, mesh, tmp_path):
    job = q.add(mesh, name="a")
    worker = Worker(q, plan=recorded_plan, connect=lambda: ScriptedLink(tmp_path / "k.log"),
                    runner=BrokenRunner(), options=WorkerOptions(exit_when_empty=True))
    with pytest.raises(ValueError, match="fds_to_keep"):
        worker.run()
    messages = [(e.level, e.message) for e in q.logs(after=0)]
    assert ("error", "worker crashed: ValueError('bad value(s) in fds_to_keep')") in messages
    assert ("info", "worker stopped: crashed: bad value(s) in fds_to_keep") in messages
    j = q.get(job.id)
    assert j.state is S.INTERRUPTED and "the worker crashed (bad value(s)" in j.reason
    _, status = q.machine_status()
    assert status["stage"] == "stopped"
