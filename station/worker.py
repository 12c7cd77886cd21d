"""The unattended worker: takes jobs in queue order, plans, transfers and knits them.

One worker per data root (an exclusive ``flock`` on ``<root>/worker.lock``); holding it is what
makes start-up recovery safe: any job still *held by a worker* in the database belongs to a
worker that died. A job it left on the machine (transferring, ready, knitting) is settled by the
machine's own report (``station.reconcile``: followed, done, sent again, or interrupted at the
course the machine names); any other held job, and one the machine cannot be asked about,
becomes ``interrupted`` and, unless ``unattended``, the queue is paused for the operator.
Interrupted jobs are never resumed automatically: the operator chooses (``queue retry JOB
[--from-course N]``).

Per job: ``queued -> planning`` (the stage runs in a child process) ``-> planned``; then wait
for the machine to be idle, ``-> transferring`` (retried up to ``transfer_retries`` times)
``-> ready -> knitting`` (the last confirmed course is written back as it goes) ``-> done``, or
``-> planned`` again for the next copy. While a job knits, the next queued job is planned
ahead in a background thread (its own child process, ``WorkerOptions.plan_ahead``): it is
claimed by the same ``queued -> planning`` compare-and-set, so it is planned once, and the loop
waits for that plan before choosing its next job, so queue order holds. A kill -9 leaves it
``planning``, which start-up recovery turns into ``interrupted`` like any held job. A machine
fault fails the job with its course and pauses the queue. Every step is a compare-and-set in
the queue, so an operator's cancel from another process is noticed at the next step (and stops
knitting at the next course).

Each worker is a named *station* (``station.queue.stations``): it registers its name (refused
while another live worker has it), heartbeats from a thread, and takes work with
``JobQueue.claim`` (one transaction; only jobs whose pins it fits). Start-up recovery touches
only the jobs this station held, and each heartbeat also expires stations silent past their
lease (their jobs become ``interrupted``); a station that finds its own lease lost stops. On
SQLite the data root's ``worker.lock`` still allows one worker. Job files are checked against
the hashes the queue recorded before planning and before transfer. An idle worker waits on a
queue watch (``JobQueue.watch``: LISTEN/NOTIFY on PostgreSQL), not on a timer.

``request_stop`` (called from SIGTERM/SIGINT handlers) stops at the next safe point: planning
is killed and the job goes back to ``queued``; a transfer is abandoned (``planned``); knitting
is stopped and the job is ``interrupted`` at its course.
"""

from __future__ import annotations

import fcntl
import os
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from drivers.link.error_codes import ErrorCode
from planner.errors import KnitStationError, MachineError
from planner.progress import Progress, no_progress
from planner.text import plural
from station.jobs import Job, JobState, JobStateError
from station.machine_link import KnitStopped, LinkSnapshot, MachineLink
from station.queue import JobQueue, StationInfo
from station.queue.errors import JobFileChanged
from station.queue.hashes import check_files, file_hash
from station.queue.stations import lost_reason
from station.reconcile import ON_MACHINE, decide, program_digest, program_name
from station.stages import PlanRequest, PlanStage, PlanStopped, ProcessPlanRunner

S = JobState


class WorkerLockError(KnitStationError):
    """Another worker already runs on this data root."""


@dataclass(frozen=True)
class WorkerOptions:
    transfer_retries: int = 3
    poll_seconds: float = 0.5
    idle_timeout: float = 600.0
    unattended: bool = False
    exit_when_empty: bool = False  # return once nothing is runnable (demo, scripts, tests)
    status_interval: float = 0.25  # at most this often a progress write to the database
    plan_ahead: bool = True  # plan the next queued job while the current one knits
    rescan_seconds: float = 5.0  # an idle worker re-reads the queue at least this often


@dataclass
class WorkerSummary:
    done: list[int] = field(default_factory=list)
    exported: list[int] = field(default_factory=list)  # written to a stick (drive:// port)
    failed: list[int] = field(default_factory=list)
    recovered: list[int] = field(default_factory=list)  # left interrupted at start-up
    reconciled: list[int] = field(default_factory=list)  # settled by the machine's report
    stopped: str = ""  # why run() returned
    paused: str = ""  # the queue's pause reason when run() returned ("" = not paused)
    # the pause is this run's own (a machine fault, an unreachable machine, a stick problem),
    # not one set before the loop started: ``worker --once`` then exits non-zero (the
    # machine's exit code), since jobs are left waiting for someone
    paused_by_worker: bool = False
    signalled: bool = False  # stopped by request_stop (a signal or the UI)


class _Stop(Exception):
    pass


def default_station(name: str | None = None, machine: str = "sim") -> StationInfo:
    """This host as a station with the default machine profile (tests, the demo)."""
    from planner.profile import MachineProfile

    profile = MachineProfile()
    host = socket.gethostname()
    return StationInfo(name=name or host.split(".")[0], host=host, pid=os.getpid(),
                       machine=machine, gauge=profile.gauge, needles=profile.needles,
                       carriers=len(profile.carriers))


class _Busy(Exception):
    """The machine is held by another host (``drivers/PROTOCOL.md``, one host per machine)."""


class _MachineControl:
    """While one job knits: an abort the operator asked for, and the time spent paused (kept
    out of the ETA, which would otherwise grow with every minute of a pause)."""

    def __init__(self, t0: float):
        self.t0 = t0
        self.aborted = ""
        self.last_look = 0.0
        self.paused_since: float | None = None
        self.paused_total = 0.0

    def note_state(self, state: str, now: float) -> None:
        if state == "paused" and self.paused_since is None:
            self.paused_since = now
        elif state != "paused" and self.paused_since is not None:
            self.paused_total += now - self.paused_since
            self.paused_since = None

    def knitting_seconds(self, now: float) -> float:
        paused = self.paused_total + (now - self.paused_since if self.paused_since else 0.0)
        return now - self.t0 - paused


class Worker:
    def __init__(self, queue: JobQueue, *, plan: PlanStage,
                 connect: Callable[[], MachineLink], options: WorkerOptions | None = None,
                 runner=None, progress: Progress = no_progress,
                 clock: Callable[[], float] = time.monotonic,
                 station: StationInfo | None = None):
        self.queue = queue
        self.station = station or default_station()
        # the jobs start-up recovery may touch: on a shared queue only this station's
        self._mine = None if queue.engine == "sqlite" else self.station.name
        self._token = ""
        self._beat: threading.Thread | None = None
        self._watch = None
        self.options = options or WorkerOptions()
        self._plan = plan
        self._connect = connect
        self._runner = runner or ProcessPlanRunner()
        self._progress = progress  # for a console (the demo); the UI reads the database
        self._clock = clock
        self._stop = threading.Event()
        self._stop_reason = ""
        self._link: MachineLink | None = None
        self._lock_file = None
        self._status: dict = {"pid": os.getpid(), "job": None, "stage": "starting"}
        self._last_publish = 0.0
        self._ahead: threading.Thread | None = None  # planning the next job while one knits
        self._ahead_ended: list[tuple[int, JobState]] = []  # (job id, end) for the summary
        self._ahead_status: dict | None = None  # its progress, merged into the status

    # -- control ------------------------------------------------------------------------------

    def request_stop(self, reason: str = "stop requested") -> None:
        """Ask the worker to stop at the next safe point (thread- and signal-safe)."""
        if not self._stop.is_set():
            self._stop_reason = reason
            self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def _acquire_lock(self) -> None:
        """SQLite: one worker per data root (``worker.lock``), which then owns the station
        row whatever it says. PostgreSQL: the station name is the lock (``register_station``
        refuses a name another live worker has)."""
        if self.queue.engine == "sqlite":
            self._flock()
        try:
            self._token = self.queue.register_station(self.station,
                                                      force=self.queue.engine == "sqlite")
        except BaseException:
            self._release_lock()
            raise

    def _flock(self) -> None:
        path = self.queue.data_root / "worker.lock"
        f = open(path, "a+")  # held for the worker's lifetime
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "?"
            f.close()
            raise WorkerLockError(f"another worker (pid {holder}) is running on "
                                  f"{self.queue.data_root}; stop it first") from None
        f.truncate(0)
        f.write(str(os.getpid()))
        f.flush()
        self._lock_file = f

    def _release_lock(self) -> None:
        if self._token:
            try:
                self.queue.release_station(self.station.name, self._token)
            except KnitStationError as exc:  # the database went away: the lease frees it
                self.queue.log("worker", f"releasing the station: {exc}", level="warning")
            self._token = ""
        if self._lock_file is not None:
            fcntl.flock(self._lock_file, fcntl.LOCK_UN)
            self._lock_file.close()
            self._lock_file = None

    # -- main loop ----------------------------------------------------------------------------

    def run(self) -> WorkerSummary:
        summary = WorkerSummary()
        self._acquire_lock()
        try:
            self._start_heartbeat()
            self._watch = self.queue.watch()
            follow = self._reconcile(summary)
            recovered = self.queue.recover_interrupted("worker restarted after a crash",
                                                       keep=[j.id for j in follow],
                                                       station=self._mine)
            summary.recovered += [j.id for j in recovered]
            for job in recovered:
                self.queue.log("worker", f"job {job.id} {job.name}: interrupted ({job.reason})",
                               level="warning", job_id=job.id)
            if self.options.unattended:
                if self.queue.paused:
                    self.queue.resume("worker started with --unattended")
            elif summary.recovered:
                self.queue.pause(f"{plural(len(summary.recovered), 'job')} interrupted by a "
                                 "crash; check the machine, retry them, then resume the queue")
            # a pause set before now (by the operator, or for jobs a crash interrupted, which
            # the log and the job states already tell) is not this run's fault
            pause_at_start = self.queue.pause_reason if self.queue.paused else None
            self.queue.log("worker", f"worker started: station {self.station.name} "
                           f"(pid {os.getpid()}, machine {self.station.machine})")
            try:
                for job in follow:  # jobs the machine still knits: follow them first
                    self._count(summary, job, self._follow(self._link, job, program_name(job)))
                self._loop(summary)
            except Exception as exc:
                self.request_stop(f"worker crashed: {exc}")  # ends a look-ahead plan first
                self._join_ahead(summary)
                self._crashed(summary, exc)
                raise
            summary.paused = self.queue.pause_reason if self.queue.paused else ""
            summary.paused_by_worker = bool(summary.paused) and summary.paused != pause_at_start
        finally:
            if self._ahead is not None and self._ahead.is_alive():
                self.request_stop("worker stopping")  # kills the look-ahead planning child
            self._join_ahead(summary)
            self._set_status(stage="stopped", job=None, force=True)
            if self._link is not None:
                try:
                    self._link.close()
                except KnitStationError as exc:
                    self.queue.log("worker", f"closing the link: {exc}", level="warning")
            self.queue.log("worker", f"worker stopped: {summary.stopped}")
            self._stop_heartbeat()
            if self._watch is not None:
                self._watch.close()
                self._watch = None
            self._release_lock()
        return summary

    # -- heartbeat ----------------------------------------------------------------------------

    def _start_heartbeat(self) -> None:
        self._beat_stop = threading.Event()
        self._beat_wake = threading.Event()  # a stage change: beat now (the shop view)
        self._beat = threading.Thread(target=self._heartbeat_loop, name="station-heartbeat",
                                      daemon=True)
        self._beat.start()

    def _stop_heartbeat(self) -> None:
        if self._beat is not None:
            self._beat_stop.set()
            self._beat_wake.set()
            self._beat.join()
            self._beat = None

    def _heartbeat_loop(self) -> None:
        """Every third of the lease, and at once when the stage changes: say this station is
        alive and what it does, and expire stations that stopped saying so. A lost lease
        stops this worker."""
        interval = max(0.2, self.station.lease / 3)
        while True:
            self._beat_wake.wait(interval)
            self._beat_wake.clear()
            if self._beat_stop.is_set():
                return
            status = self._status
            job = status.get("job") or {}
            try:
                alive = self.queue.heartbeat(self.station.name, self._token,
                                             state=str(status.get("stage", "")),
                                             job_id=job.get("id"), course=status.get("course"),
                                             status={k: v for k, v in status.items()
                                                     if k in ("stage", "course", "courses",
                                                              "eta", "paused")})
                for lost in self.queue.expire_stations():
                    self.queue.log("worker", f"job {lost.id} {lost.name}: interrupted: "
                                   f"{lost.reason}", level="warning", job_id=lost.id)
            except KnitStationError as exc:  # the database is away: try again next beat
                self._status = dict(self._status, heartbeat_error=str(exc))
                continue
            if not alive:
                self.request_stop(f"station {self.station.name} lost its lease (silent past "
                                  f"{self.station.lease:g} s; its jobs were interrupted)")
                return

    def _wait_change(self) -> None:
        """Idle: sleep until the queue changes (a push from the watch), a stop request, or
        ``rescan_seconds`` (a safety net; the watch makes it rarely matter)."""
        deadline = self._clock() + self.options.rescan_seconds
        step = min(0.25, self.options.poll_seconds)
        while not self._stop.is_set() and self._clock() < deadline:
            if self._watch is None:
                self._stop.wait(self.options.poll_seconds)
                return
            if self._watch.wait(step):
                return

    def _crashed(self, summary: WorkerSummary, exc: Exception) -> None:
        """A bug or an unexpected error ends the worker: say why in the log and in the summary,
        and release the jobs it held (``interrupted``, as a restart would), so none stays
        "planning (worker N)" behind a worker that is gone."""
        summary.stopped = f"crashed: {exc}" if str(exc) else f"crashed: {exc!r}"
        self.queue.log("worker", f"worker crashed: {exc!r}", level="error")
        for job in self.queue.recover_interrupted(f"the worker crashed ({exc})",
                                                  station=self._mine):
            self.queue.log("worker", f"job {job.id} {job.name}: interrupted ({job.reason})",
                           level="warning", job_id=job.id)

    def _loop(self, summary: WorkerSummary) -> None:
        while True:
            self._join_ahead(summary)  # the next job's plan first, so queue order holds
            if self._stop.is_set():
                summary.stopped = self._stop_reason
                summary.signalled = True
                return
            if self.queue.paused:
                self._set_status(stage="paused", job=None)
                if self.options.exit_when_empty:
                    summary.stopped = f"queue paused: {self.queue.pause_reason}"
                    return
                self._wait_change()
                continue
            job = self.queue.next_runnable(self.station)
            if job is None:
                self._set_status(stage="idle", job=None)
                if self.options.exit_when_empty:
                    summary.stopped = "no more jobs"
                    return
                self._wait_change()
                continue
            if job.state is S.PLANNED:  # the machine must be free before the claim
                link = self._machine()
                if link is None or not self._wait_idle(link, job):
                    continue
            job = self.queue.claim(self.station)
            if job is None:  # another station was quicker
                continue
            try:
                end = self._plan_job(job) if job.state is S.PLANNING else self._knit_job(job)
            except JobStateError as exc:  # someone else changed the job: theirs wins
                self.queue.log("worker", f"job {job.id}: left alone: {exc}", job_id=job.id)
                continue
            self._count(summary, job, end)

    @staticmethod
    def _count(summary: WorkerSummary, job: Job, end: JobState) -> None:
        if end is S.DONE:
            summary.done.append(job.id)
        elif end is S.EXPORTED:
            summary.exported.append(job.id)
        elif end is S.FAILED:
            summary.failed.append(job.id)

    # -- start-up: ask the machine about jobs a dead worker left on it -----------------------

    def _reconcile(self, summary: WorkerSummary) -> list[Job]:
        """Apply ``station.reconcile.decide`` to every job left transferring, ready or
        knitting; returns the jobs to follow (the machine still knits them)."""
        self._take_back_lost_jobs()
        held = self.queue.jobs(ON_MACHINE, station=self._mine)
        if not held:
            return []
        report, unreachable = None, ""
        try:
            self._link = self._link or self._connect()
            report = self._link.machine_status()
        except KnitStationError as exc:
            unreachable = str(exc)
            self._drop_link()
        follow = []
        for job in held:
            try:
                digest = program_digest(self.queue.folder(job) / job.artefacts.get("dat", ""))
            except OSError:
                digest = ""  # no program file: it cannot be the machine's
            verdict = decide(job, report, digest, unreachable=unreachable)
            self.queue.log("worker", f"job {job.id} {job.name}: {verdict.reason}",
                           level="info" if verdict.action in ("follow", "done") else "warning",
                           job_id=job.id)
            if verdict.action == "follow":
                if job.state is not S.KNITTING:
                    job = self.queue.transition(job.id, S.KNITTING, verdict.reason,
                                                expect=job.state, last_course=verdict.course)
                else:
                    job = self.queue.update(job.id, expect=S.KNITTING, reason=verdict.reason,
                                            last_course=verdict.course)
                follow.append(job)
                summary.reconciled.append(job.id)
            elif verdict.action == "done":
                if job.state is S.READY:
                    job = self.queue.transition(job.id, S.KNITTING, "started by the worker "
                                                "that died", expect=S.READY)
                self._count(summary, job, self._knitted(job, verdict.courses, None,
                                                        verdict.reason))
                summary.reconciled.append(job.id)
            elif verdict.action == "resend":
                self.queue.transition(job.id, S.PLANNED, verdict.reason, expect=job.state)
                summary.reconciled.append(job.id)
            else:
                course = {} if verdict.course is None else {"last_course": verdict.course}
                self.queue.transition(job.id, S.INTERRUPTED, verdict.reason, expect=job.state,
                                      **course)
                summary.recovered.append(job.id)
        return follow

    def _take_back_lost_jobs(self) -> None:
        """Shop: jobs other stations interrupted because this one was silent past its lease
        (and nobody retried since) go back to the state they had, so the machine is asked
        about them like any job a dead worker left on it."""
        if self._mine is None:
            return
        marker = lost_reason(self._mine)
        for job in self.queue.jobs((S.INTERRUPTED,), station=self._mine):
            last = self.queue.history(job.id)[-1]
            if last.new is not S.INTERRUPTED or not last.reason.startswith(marker) or \
                    last.old not in ON_MACHINE:
                continue
            try:
                self.queue.transition(job.id, last.old, f"station {self._mine} is back: asking "
                                      "its machine about the job it lost by its lease",
                                      expect=S.INTERRUPTED)
            except JobStateError:  # retried or cancelled in the meantime: theirs wins
                continue

    # -- planning -----------------------------------------------------------------------------

    def _start_ahead(self, current: Job) -> None:
        """Plan the first queued job (not ``current``) in a thread while ``current`` knits."""
        if not self.options.plan_ahead or self._stop.is_set() or self.queue.paused:
            return
        nxt = self.queue.claim(self.station, states=(S.QUEUED,))
        if nxt is None:
            return

        def plan() -> None:
            try:
                end = self._plan_job(nxt, ahead=True)
            except JobStateError as exc:  # cancelled or taken between the look and the claim
                self.queue.log("worker", f"job {nxt.id}: not planned ahead: {exc}",
                               job_id=nxt.id)
                return
            except Exception as exc:  # noqa: BLE001 - a thread must not die silently
                self.queue.log("worker", f"job {nxt.id}: planning ahead failed: {exc!r}",
                               level="error", job_id=nxt.id)
                return
            finally:
                self._ahead_status = None
            self._ahead_ended.append((nxt.id, end))

        self._ahead = threading.Thread(target=plan, name=f"plan-ahead-{nxt.id}", daemon=True)
        self._ahead.start()

    def _join_ahead(self, summary: WorkerSummary) -> None:
        if self._ahead is not None:
            self._ahead.join()
            self._ahead = None
        while self._ahead_ended:
            job_id, end = self._ahead_ended.pop(0)
            if end is S.FAILED:
                summary.failed.append(job_id)

    def _plan_job(self, job: Job, ahead: bool = False) -> JobState:
        """Plan ``job``; ``ahead``: in the look-ahead thread, so the status and the console
        stay the knitting job's and this plan's progress goes to ``status["plan_ahead"]``."""
        folder = self.queue.folder(job)  # claimed: planning, this station's
        request = PlanRequest(folder=folder, mesh=folder / job.mesh, params=job.params,
                              profile=folder / job.profile if job.profile else None,
                              job_name=job.name)
        inputs = [job.mesh, *([job.profile] if job.profile else []),
                  *(["constraints.toml"] if job.params.constraints else [])]
        try:
            check_files(job.id, folder, job.hashes, inputs)
        except JobFileChanged as exc:
            self.queue.transition(job.id, S.FAILED, str(exc), expect=S.PLANNING)
            self.queue.log("worker", str(exc), level="error", job_id=job.id)
            return S.FAILED
        if not ahead:
            self._set_status(stage="planning", job=job, force=True)
        self.queue.log("worker", f"job {job.id} {job.name}: planning"
                       + (" ahead, while another job knits" if ahead else ""), job_id=job.id)
        last_stage = [""]

        def progress(stage: str, fraction: float | None, message: str) -> None:
            if stage != last_stage[0]:
                last_stage[0] = stage
                self.queue.log("planner", f"job {job.id}: {stage}: {message}", job_id=job.id)
            if ahead:
                self._ahead_status = {"job": {"id": job.id, "name": job.name},
                                      "plan_stage": stage, "fraction": fraction}
                return
            self._set_status(stage="planning", job=job, plan_stage=stage, fraction=fraction,
                             message=message)
            self._progress(stage, fraction, message)

        t0 = self._clock()
        try:
            outcome = self._runner.run(self._plan, request, progress, self._stop.is_set)
        except PlanStopped:
            self.queue.transition(job.id, S.QUEUED, "worker stopped during planning; will plan "
                                  "again", expect=S.PLANNING)
            return S.QUEUED
        except KnitStationError as exc:
            self.queue.transition(job.id, S.FAILED, f"planning failed: {exc}", expect=S.PLANNING)
            detail = getattr(exc, "detail", "")
            self.queue.log("planner", f"job {job.id}: planning failed: {exc}"
                           + (f"\n{detail}" if detail else ""), level="error", job_id=job.id)
            return S.FAILED
        if "dat" not in outcome.artefacts or not (folder / outcome.artefacts["dat"]).is_file():
            self.queue.transition(job.id, S.FAILED, "planning produced no .dat file",
                                  expect=S.PLANNING)
            return S.FAILED
        stats = dict(job.stats) | dict(outcome.stats) | {"plan_seconds": self._clock() - t0}
        dat = outcome.artefacts["dat"]
        proof = outcome.stats.get("dat_wale_links")
        checked = (f", the decoded .dat proven on the virtual bed ({proof:g} wale, "
                   f"{outcome.stats.get('dat_course_links', 0):g} course links)"
                   if proof is not None else "" if job.params.verify else
                   ", NOT verified (--no-verify): the machine finds its faults")
        self.queue.transition(job.id, S.PLANNED, f"planned: {outcome.total_courses} courses"
                              f"{checked}",
                              expect=S.PLANNING, artefacts=dict(outcome.artefacts), stats=stats,
                              total_courses=outcome.total_courses,
                              hashes=dict(job.hashes) | {dat: file_hash(folder / dat)})
        self.queue.log("worker", f"job {job.id} {job.name}: planned ({outcome.total_courses} "
                       "courses)", job_id=job.id)
        return S.PLANNED

    # -- machine ------------------------------------------------------------------------------

    def _machine(self) -> MachineLink | None:
        if self._link is None:
            try:
                self._link = self._connect()
            except KnitStationError as exc:
                self.queue.pause(f"cannot reach the machine: {exc}")
                return None
        return self._link

    def _wait_idle(self, link: MachineLink, job: Job) -> bool:
        deadline = self._clock() + self.options.idle_timeout
        while not link.is_idle():
            self._set_status(stage="waiting for machine", job=job, link=link)
            if self._stop.is_set():
                return False
            if self._clock() > deadline:
                self.queue.pause(f"machine not idle after {self.options.idle_timeout:g} s "
                                 f"(state {link.snapshot().state}); clear it, then resume")
                return False
            self._stop.wait(self.options.poll_seconds)
        return True

    def _knit_job(self, job: Job) -> JobState:
        """``job`` was claimed (transferring, this station's): send, start, follow it."""
        link = self._machine()
        if link is None or not self._wait_idle(link, job):
            self.queue.transition(job.id, S.PLANNED, f"station {self.station.name} gave it "
                                  "back: its machine is not ready", expect=S.TRANSFERRING)
            return S.PLANNED
        if getattr(link, "exports", False):  # a USB stick: station.stick.port.DrivePort
            from station.stick.worker_export import export_planned

            # the claim took it to transferring; a stick export starts from planned
            job = self.queue.transition(job.id, S.PLANNED, f"station {self.station.name} "
                                        "exports it to the stick", expect=S.TRANSFERRING)
            return export_planned(self.queue, link, job, self._set_status)
        dat_path = self.queue.folder(job) / job.artefacts["dat"]
        try:
            check_files(job.id, dat_path.parent, job.hashes, [job.artefacts["dat"]])
            data = dat_path.read_bytes()
        except JobFileChanged as exc:
            self.queue.transition(job.id, S.FAILED, str(exc), expect=S.TRANSFERRING)
            self.queue.log("worker", str(exc), level="error", job_id=job.id)
            return S.FAILED
        except OSError as exc:
            self.queue.transition(job.id, S.FAILED, f"{dat_path}: cannot read: {exc.strerror}",
                                  expect=S.TRANSFERRING)
            return S.FAILED
        name = program_name(job)
        try:
            self._transfer(link, job, name, data)
        except _Stop:
            self.queue.transition(job.id, S.PLANNED, "worker stopped during the transfer",
                                  expect=S.TRANSFERRING)
            return S.PLANNED
        except _Busy as exc:  # another host holds the machine: the job waits, nothing failed
            self.queue.transition(job.id, S.PLANNED, f"not sent: {exc}", expect=S.TRANSFERRING)
            self.queue.pause(f"{exc}; resume the queue once the machine is free")
            self._drop_link()
            return S.PLANNED
        except MachineError as exc:
            why = (f"transfer failed after {self.options.transfer_retries} attempt(s): {exc}")
            self.queue.transition(job.id, S.FAILED, why, expect=S.TRANSFERRING)
            self.queue.pause(f"job {job.id}: {why}")
            self._drop_link()
            return S.FAILED
        self.queue.transition(job.id, S.READY, f"{name} verified on the machine",
                              expect=S.TRANSFERRING)
        if self._stop.is_set():
            self.queue.transition(job.id, S.PLANNED, "worker stopped before knitting",
                                  expect=S.READY)
            return S.PLANNED
        start = job.start_course
        try:
            link.start(name, from_course=start)
        except MachineError as exc:  # refused or unreachable: nothing was knitted
            why = f"the machine did not start {name}: {exc}"
            self.queue.transition(job.id, S.FAILED, why, expect=S.READY)
            self.queue.pause(f"job {job.id}: {why}")
            self._drop_link()
            return S.FAILED
        # recorded only once the machine acknowledged the start: a worker that dies before
        # this line leaves the job ready, and the next one asks the machine (station.reconcile)
        job = self.queue.transition(job.id, S.KNITTING, f"knitting from course {start}"
                                    if start else "knitting", expect=S.READY,
                                    last_course=start)
        self._start_ahead(job)
        return self._follow(link, job, name)

    def _transfer(self, link: MachineLink, job: Job, name: str, data: bytes) -> None:
        attempts = self.options.transfer_retries
        for attempt in range(1, attempts + 1):
            if self._stop.is_set():
                raise _Stop
            try:
                self._set_status(stage="transferring", job=job, sent=0, size=len(data),
                                 link=link, force=True)
                def sent(done: int, total: int, job: Job = job) -> None:
                    self._set_status(stage="transferring", job=job, sent=done, size=total,
                                     link=link)
                    self._progress("transfer", done / total if total else None,
                                   f"{done} of {total} bytes")

                link.upload(name, data, sent)
                self.queue.log("worker", f"job {job.id}: {name} transferred ({len(data)} bytes, "
                               f"attempt {attempt})", job_id=job.id)
                return
            except MachineError as exc:
                if getattr(exc, "code", None) == ErrorCode.BUSY:
                    raise _Busy(str(exc)) from None
                self.queue.log("machine", f"job {job.id}: transfer attempt {attempt}/{attempts} "
                               f"failed: {exc}", level="warning", job_id=job.id)
                if attempt == attempts:
                    raise
                job = self.queue.get(job.id)
                if job.state is not S.TRANSFERRING:
                    raise JobStateError(f"job {job.id}: is {job.state.value} now") from None
                self._stop.wait(min(2.0, 0.1 * 2 ** attempt))

    def _follow(self, link: MachineLink, job: Job, name: str) -> JobState:
        t0 = self._clock()
        first = job.start_course
        cancelled = [False]
        last_check = [0.0]
        self.queue.take_machine_request()  # a request left from before this job is stale
        control = _MachineControl(t0)
        shown = {"course": first, "courses": job.total_courses or None, "eta": None}

        def on_course(course: int, courses: int) -> None:
            now = self._clock()
            done = course - first
            eta = control.knitting_seconds(now) / done * (courses - course) if done > 0 \
                else None
            shown.update(course=course, courses=courses, eta=eta)
            self._set_status(stage="knitting", job=job, link=link, **shown)
            self._progress("knit", course / courses if courses else None,
                           f"course {course} of {courses}")
            if now - last_check[0] >= self.options.status_interval or course == courses:
                last_check[0] = now
                try:
                    self.queue.update(job.id, expect=S.KNITTING, last_course=course,
                                      total_courses=courses)
                except JobStateError:
                    cancelled[0] = True

        def should_stop() -> bool:
            now = self._clock()
            if now - control.last_look >= self.options.status_interval:
                control.last_look = now
                self._take_machine_request(link, job, control)
                # publish the machine's own state (paused, ...) even when no course comes
                control.note_state(link.snapshot().state, now)
                self._set_status(stage="knitting", job=job, link=link, **shown)
            return self._stop.is_set() or cancelled[0] or bool(control.aborted)

        try:
            courses = link.follow(name, from_course=first, on_course=on_course,
                                  should_stop=should_stop)
        except KnitStopped as exc:
            if control.aborted and not self._stop.is_set() and not cancelled[0]:
                why = f"aborted at course {exc.course}: {control.aborted}"
                self.queue.transition(job.id, S.INTERRUPTED, why, expect=S.KNITTING,
                                      last_course=exc.course)
                self.queue.pause(f"job {job.id} {job.name}: {why}; retry it (from course "
                                 f"{exc.course}) or cancel it, then resume the queue")
                return S.INTERRUPTED
            if cancelled[0]:
                self.queue.log("worker", f"job {job.id}: knitting stopped at course "
                               f"{exc.course}: the job was cancelled", job_id=job.id)
                return S.CANCELLED
            self.queue.transition(job.id, S.INTERRUPTED, f"worker stopped at course "
                                  f"{exc.course}: {self._stop_reason}", expect=S.KNITTING,
                                  last_course=exc.course)
            return S.INTERRUPTED
        except MachineError as exc:
            course = getattr(exc, "course", None)
            if course is None:
                course = self.queue.get(job.id).last_course
            why = f"machine fault at course {course}: {_fault_text(exc, course)}"
            try:
                self.queue.transition(job.id, S.FAILED, why, expect=S.KNITTING,
                                      last_course=course)
            finally:
                # the job's reason says what happened at which course; the pause says what to
                # do (the course once more: where to retry from)
                self.queue.pause(f"job {job.id} {job.name}: {_fault_text(exc, course)}; fix the "
                                 f"machine, then retry the job from course {course} and resume")
                self._set_status(stage="fault", job=job, course=course, link=link, force=True)
            return S.FAILED
        seconds = self._clock() - t0
        return self._knitted(job, courses, seconds,
                             f"knitted {courses} courses in {seconds:.1f} s")

    def _knitted(self, job: Job, courses: int, seconds: float | None, why: str) -> JobState:
        """The machine finished a copy of ``job`` (knitting): the next copy, or done."""
        job = self.queue.get(job.id)
        copies_done = job.copies_done + 1
        stats = dict(job.stats) | {"courses": courses}
        if seconds is not None:
            stats["knit_seconds"] = seconds
        if copies_done < job.copies:
            self.queue.transition(job.id, S.PLANNED, f"copy {copies_done} of {job.copies} "
                                  f"done: {why}", expect=S.KNITTING, copies_done=copies_done,
                                  start_course=0, last_course=courses, stats=stats)
            return S.PLANNED
        self.queue.transition(job.id, S.DONE, why, expect=S.KNITTING,
                              copies_done=copies_done, last_course=courses, stats=stats)
        self.queue.log("worker", f"job {job.id} {job.name}: done", job_id=job.id)
        return S.DONE

    def _take_machine_request(self, link: MachineLink, job: Job,
                              control: _MachineControl) -> None:
        """Carry out an operator's pause / resume / abort (``JobQueue.request_machine``) on
        this thread, the one that owns the link."""
        request = self.queue.take_machine_request()
        if request is None:
            return
        action, reason = request
        if action == "abort":
            control.aborted = reason or "aborted by the operator"
            return
        try:
            link.pause() if action == "pause" else link.resume()
        except MachineError as exc:
            self.queue.log("machine", f"job {job.id}: {action} refused: {exc}",
                           level="warning", job_id=job.id)
            return
        self.queue.log("machine", f"job {job.id}: machine {action}d ({reason})", job_id=job.id)

    def _drop_link(self) -> None:
        if self._link is not None:
            try:
                self._link.close()
            except KnitStationError:
                pass
            self._link = None

    # -- status for the UI --------------------------------------------------------------------

    def _set_status(self, *, stage: str, job: Job | None, link: MachineLink | None = None,
                    force: bool = False, **extra) -> None:
        now = self._clock()
        status = {"pid": os.getpid(), "stage": stage, "paused": self.queue.paused,
                  "job": None if job is None else {"id": job.id, "name": job.name}, **extra}
        ahead = self._ahead_status
        if ahead is not None:
            status["plan_ahead"] = ahead
        link = link or self._link
        if link is not None:
            snap: LinkSnapshot = link.snapshot()
            status["link"] = snap.to_dict()
        changed = status.get("stage") != self._status.get("stage")
        self._status = status
        if changed and self._beat is not None:
            self._beat_wake.set()
        if force or changed or now - self._last_publish >= self.options.status_interval:
            self._last_publish = now
            self.queue.set_machine_status(status)


def _fault_text(exc: Exception, course: int) -> str:
    """The fault's own words without the session's "the machine stopped at course N: "
    opening: the reason already starts with the course (it was said four times)."""
    text = str(exc)
    opening = f"the machine stopped at course {course}: "
    return text[len(opening):] if text.startswith(opening) else text


def install_signal_handlers(worker: Worker) -> None:
    """SIGTERM and SIGINT ask the worker to stop cleanly (a second one is not special)."""
    import signal

    def handler(signum, frame):
        worker.request_stop(f"signal {signal.Signals(signum).name}")

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def data_root_lock_holder(data_root: Path) -> int | None:
    """The pid in ``worker.lock`` if a worker holds it now, else None (for the UI)."""
    path = Path(data_root) / "worker.lock"
    if not path.is_file():
        return None
    with open(path) as f:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            text = f.read().strip()
            return int(text) if text.isdigit() else -1
        fcntl.flock(f, fcntl.LOCK_UN)
    return None
