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

import ctypes
import multiprocessing as mp
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from planner.errors import KnitStationError
from planner.params import PlanParams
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

    def __init__(self, message: str, exit_code: int = 1, detail: str = ""):
        super().__init__(message)
        self.exit_code = exit_code
        self.detail = detail  # the child's traceback for an internal error


class PlanStopped(KnitStationError):
    """Planning was stopped on request before it finished (nothing was kept)."""


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent(parent_pid: int) -> None:
    """A worker killed with SIGKILL cannot stop its planning child, which would go on writing
    into a job folder the next worker has marked interrupted: on Linux ask the kernel to kill
    this process when its parent dies, and exit if that already happened."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass  # no prctl in this libc: the parent-pid check below still catches a dead parent
    if os.getppid() != parent_pid:
        os._exit(1)


def _send_output_to(path: Path) -> None:
    """Point this process's stdout and stderr (the file descriptors, so C libraries and
    warnings follow) at ``path``, appended."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)


@contextmanager
def _stderr_with_a_descriptor() -> Iterator[None]:
    """Textual replaces ``sys.stderr`` with a capture whose ``fileno()`` is -1, and the
    multiprocessing resource tracker (started with the first child) passes
    ``sys.stderr.fileno()`` to the process it spawns: -1 fails every start with "bad value(s)
    in fds_to_keep". While a child starts, ``sys.stderr`` is the process's real one."""
    try:
        usable = sys.stderr is not None and sys.stderr.fileno() >= 0
    except (AttributeError, OSError, ValueError):
        usable = True  # the tracker skips a stream without a descriptor
    if usable or sys.__stderr__ is None:
        yield
        return
    captured, sys.stderr = sys.stderr, sys.__stderr__
    try:
        yield
    finally:
        sys.stderr = captured


def _child(stage: PlanStage, request: PlanRequest, conn, parent_pid: int | None = None,
           output: str | None = None) -> None:
    # A forked child inherits the worker's handlers: SIGTERM must kill it (that is how the
    # parent stops it) and Ctrl-C in the terminal is the parent's to handle.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # This process only writes the job's folder: every file it makes is born private (0600),
    # whatever umask the station was started with.
    os.umask(0o077)
    if parent_pid is not None:
        _die_with_parent(parent_pid)
    if output:
        _send_output_to(Path(request.folder) / output)
    def progress(name: str, fraction: float | None, message: str) -> None:
        conn.send(("progress", name, fraction, message))

    try:
        outcome = stage(request, progress)
        conn.send(("done", outcome))
    except KnitStationError as exc:
        conn.send(("error", str(exc), exc.exit_code, ""))
    except BaseException as exc:  # a bug in a stage: keep the traceback for the log
        conn.send(("error", f"internal error in planning: {exc!r}", 1, traceback.format_exc()))
    finally:
        conn.close()


class ProcessPlanRunner:
    """Runs one stage call at a time in a fresh child process (``spawn`` by default: safe with
    threads in the parent, such as the TUI's). ``output``: a file name in the job folder that
    takes the child's stdout and stderr (the UI's terminal is the screen: a warning printed
    there would tear it); None leaves them on the parent's."""

    def __init__(self, start_method: str = "spawn", poll: float = 0.05,
                 output: str | None = None):
        self._ctx = mp.get_context(start_method)
        self._poll = poll
        self._output = output

    def run(self, stage: PlanStage, request: PlanRequest, progress: Progress,
            should_stop: Callable[[], bool]) -> PlanOutcome:
        parent, child = self._ctx.Pipe(duplex=False)
        proc = self._ctx.Process(target=_child, args=(stage, request, child, os.getpid(),
                                                      self._output),
                                 daemon=True, name="knit-station-plan")
        with _stderr_with_a_descriptor():
            proc.start()
        child.close()
        try:
            while True:
                if should_stop():
                    proc.terminate()
                    proc.join(1.0)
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
                        raise StageFailed(msg[1], msg[2], msg[3])
        finally:
            parent.close()
            proc.join(0 if should_stop() else 5)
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


class NoProgramError(KnitStationError):
    """The planner ran but stopped before a knitting program (a stage is missing or refused)."""


def plan_folder(mesh: Path, params: PlanParams, out: Path, profile: Path | None,
                progress: Progress) -> PlanOutcome:
    """The real planning stage: ``planner.pipeline.plan_mesh`` (mesh → forms → knit graph →
    ``program.k``, bed-checked and proven) into ``out``, then ``drivers.shima.encode_dat`` →
    ``out/program.dat``, written only once the decoded .dat passed the virtual bed and the
    fidelity proof (``drivers.shima.verify``; a failure fails the job with the reason).

    ``params.constraints`` relative to ``out`` (a job folder holds its own copy). Figures:
    stitches (knit-graph nodes), courses and passes of the program, .dat bytes.
    """
    from dataclasses import replace

    from drivers.shima import encode_dat
    from drivers.shima.verify import verify_dat
    from planner.pipeline import plan_mesh
    from planner.profile import load_profile
    from simulators.passes import course_count, split_passes

    out = Path(out)
    constraints = params.constraints
    if constraints is not None and not Path(constraints).is_absolute():
        constraints = str(out / constraints)
    params = replace(params, profile=str(profile) if profile else None, constraints=constraints)
    result = plan_mesh(mesh, params, out, progress)
    if result.program is None:
        skipped = "; ".join(f"{k}: {v}" for k, v in result.report.skipped.items())
        raise NoProgramError(f"{mesh}: planning stopped before a knitting program"
                             + (f" ({skipped})" if skipped else ""))
    program = result.program.program
    progress("dat", 0.0, "encoding the Shima .dat")
    machine = load_profile(profile)
    data = encode_dat(program, machine)
    # the proof again, on the program the machine will get: the decoded .dat
    verdict = (verify_dat(data, machine, graph=result.graph, knitout=program,
                          progress=progress) if params.verify else None)
    (out / "program.dat").write_bytes(data)
    passes = split_passes(program)
    courses = course_count(passes)
    progress("dat", 1.0, f"program.dat: {len(data)} bytes, {courses} courses")
    artefacts = {role: Path(p).name for role, p in result.artefacts.items()}
    artefacts["dat"] = "program.dat"
    stats = {"courses": courses, "passes": len(passes), "dat_bytes": len(data)}
    if verdict is not None:
        stats |= {"dat_wale_links": verdict.wale_links, "dat_course_links": verdict.course_links}
    if result.trace is not None:
        stats["stitches"] = int(result.trace.graph.n)
    return PlanOutcome(artefacts=artefacts, total_courses=courses, stats=stats)


def plan_job(request: PlanRequest, progress: Progress) -> PlanOutcome:
    """``plan_folder`` for a queued job (what ``knit-station worker`` runs in its child); the
    folder is sealed afterwards (files 0600, folders 0700), whichever process ran it."""
    from station.jobs.private import seal_folder

    try:
        return plan_folder(request.mesh, request.params, request.folder, request.profile,
                           progress)
    finally:
        seal_folder(request.folder)
