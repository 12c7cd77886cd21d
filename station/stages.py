"""The planning stage the worker runs for a job, and how it is run (in a separate process).

``PlanRequest`` is what the stage gets (the job folder and inputs), ``PlanOutcome`` what it
gives back (artefact file names inside the folder, figures, the course count). A stage is a
picklable callable ``stage(request, progress) -> PlanOutcome``; the worker is given one, so a
test can give it the real planner on a tiny mesh.

``ProcessPlanRunner`` runs the stage in a child process (the planner is CPU-bound numpy work:
kept off the worker's and the UI's interpreter, and killable when the worker is told to stop);
progress comes back over a pipe. Errors come back as their message and exit code, because
exception classes with keyword-only constructors do not survive pickling.
"""

from __future__ import annotations

import multiprocessing as mp
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from planner.errors import KnitStationError
from planner.pipeline import PlanParams
from planner.progress import Progress


@dataclass(frozen=True)
class PlanRequest:
    folder: Path
    mesh: Path
    params: PlanParams
    profile: Path | None
    job_name: str = ""


@dataclass(frozen=True)
class PlanOutcome:
    artefacts: dict[str, str]  # role -> file name in the job folder ("dat" is required)
    total_courses: int
    stats: dict[str, float] = field(default_factory=dict)


PlanStage = Callable[[PlanRequest, Progress], PlanOutcome]


class StageFailed(KnitStationError):
    """A stage failed in the child process; carries the original message and exit code."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


class PlanStopped(KnitStationError):
    """Planning was stopped on request before it finished (nothing was kept)."""


def _child(stage: PlanStage, request: PlanRequest, conn) -> None:
    def progress(name: str, fraction: float | None, message: str) -> None:
        conn.send(("progress", name, fraction, message))

    try:
        outcome = stage(request, progress)
        conn.send(("done", outcome))
    except KnitStationError as exc:
        conn.send(("error", str(exc), exc.exit_code))
    except BaseException as exc:  # a bug in a stage: keep the traceback for the log
        conn.send(("error", f"internal error in planning: {exc!r}\n{traceback.format_exc()}", 1))
    finally:
        conn.close()


class ProcessPlanRunner:
    """Runs one stage call at a time in a fresh child process (``spawn`` by default: safe with
    threads in the parent, such as the TUI's)."""

    def __init__(self, start_method: str = "spawn", poll: float = 0.05):
        self._ctx = mp.get_context(start_method)
        self._poll = poll

    def run(self, stage: PlanStage, request: PlanRequest, progress: Progress,
            should_stop: Callable[[], bool]) -> PlanOutcome:
        parent, child = self._ctx.Pipe(duplex=False)
        proc = self._ctx.Process(target=_child, args=(stage, request, child), daemon=True,
                                 name="knit-station-plan")
        proc.start()
        child.close()
        try:
            while True:
                if should_stop():
                    proc.terminate()
                    raise PlanStopped("planning stopped on request")
                if parent.poll(self._poll):
                    try:
                        msg = parent.recv()
                    except EOFError:
                        proc.join(5)
                        raise StageFailed(f"planning process died (exit code {proc.exitcode}) "
                                          "without a result") from None
                    if msg[0] == "progress":
                        progress(msg[1], msg[2], msg[3])
                    elif msg[0] == "done":
                        return msg[1]
                    else:
                        raise StageFailed(msg[1], msg[2])
        finally:
            parent.close()
            proc.join(5)
            if proc.is_alive():
                proc.kill()
                proc.join()


class InlinePlanRunner:
    """Runs the stage in the calling thread (no isolation, cannot be stopped mid-stage): for
    callers that are already off the UI thread and want no process start-up cost."""

    def run(self, stage: PlanStage, request: PlanRequest, progress: Progress,
            should_stop: Callable[[], bool]) -> PlanOutcome:
        if should_stop():
            raise PlanStopped("planning stopped on request")
        return stage(request, progress)
