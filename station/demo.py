"""``run_demo``: the README's main job on a fresh machine, through the product's own path.

A fresh data root (its own queue, never the operator's) gets one job for the bundled sleeve
(``station/data/sleeve.obj``, start loop 0 = wrist, end loop 1 = shoulder); the worker plans it
in a child process (mesh → stripes → knit graph → ``program.k`` → ``program.dat``), starts the
bundled simulator, transfers the file (verified, committed), knits it and stops. The summary
names the figures and where the files are.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from planner.errors import KnitStationError, MachineError
from planner.params import PlanParams
from planner.progress import Progress, no_progress
from station.config import StationConfig
from station.data import DEMO_MESH
from station.jobs import JobState
from station.queue import JobQueue
from station.session_link import open_machine
from station.stages import plan_job
from station.worker import Worker, WorkerOptions

DEMO_PARAMS = PlanParams(start=(0,), end=(1,), course_height=4.0, wale_width=4.0)


class DemoFailed(KnitStationError):
    """The demo job did not finish (the message has the job's reason and folder)."""


@dataclass(frozen=True)
class DemoSummary:
    job_id: int
    folder: Path
    stitches: int
    courses: int
    passes: int
    plan_seconds: float
    knit_seconds: float
    total_seconds: float
    files: dict[str, Path] = field(default_factory=dict)


def run_demo(out: Path, *, mesh: Path = DEMO_MESH, params: PlanParams = DEMO_PARAMS,
             sim_speed: float = 0.0, progress: Progress = no_progress) -> DemoSummary:
    """Plan, encode and knit ``mesh`` on the bundled simulator with ``out`` as data root."""
    t0 = time.monotonic()
    out = Path(out).expanduser().resolve()
    cfg = StationConfig(data_root=out, sim_speed=sim_speed, source="demo")
    with JobQueue(out) as queue:
        job = queue.add(mesh, name="demo-" + Path(mesh).stem, params=params)
        worker = Worker(queue, plan=plan_job, connect=lambda: open_machine(cfg),
                        options=WorkerOptions(exit_when_empty=True, poll_seconds=0.05,
                                              unattended=True),
                        progress=progress)
        worker.run()
        job = queue.get(job.id)
        folder = queue.folder(job)
        if job.state is not JobState.DONE:
            err = MachineError if job.state is JobState.FAILED and "machine" in job.reason \
                else DemoFailed
            raise err(f"demo job {job.id} ended {job.state.value}: {job.reason} (files in "
                      f"{folder}, log in {queue.path})")
        files = {role: folder / name for role, name in job.artefacts.items()}
        st = job.stats
        return DemoSummary(job_id=job.id, folder=folder, stitches=int(st.get("stitches", 0)),
                           courses=int(st.get("courses", job.total_courses)),
                           passes=int(st.get("passes", 0)),
                           plan_seconds=float(st.get("plan_seconds", 0.0)),
                           knit_seconds=float(st.get("knit_seconds", 0.0)),
                           total_seconds=time.monotonic() - t0, files=files)
