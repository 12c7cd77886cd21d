"""The software knitting machine: file memory, job control and knitting on the virtual V-bed.

This is the device *application*, free of any link: ``simulators.device`` feeds it requests
from the protocol and sends back what ``tick`` returns. It models a file-store machine (the
Shima way): receive a file by offset → verify → commit (container checked, then selected) →
start (decoded and range-checked) → knit pass by pass on ``planner.knitout.bed.VirtualBed`` →
progress per course → finished, or a fault with the course and the reason. Job states use the
session's names: idle, ready, knitting, paused, finished, fault.

Time: ``speed`` is carriage passes (``.dat`` rows) per second; ``None`` knits as fast as the
host polls (at most ``BATCH`` passes per ``tick``), which is what tests use. Courses and passes
are 1-based in reports; a fault names the course in progress (courses done + 1).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from drivers.link.error_codes import ErrorCode
from planner.errors import KnitStationError, MachineError
from planner.knitout.program import Program
from planner.profile import MachineProfile
from simulators.filestore import FileStore, StoreError
from simulators.passes import Pass, course_count, split_passes
from simulators.shop_faults import ShopFaults
from simulators.validate import ProgramRejected, check_container, load_program

BATCH = 64
FIRMWARE = "knit-sim 0.1"
CAPACITY = 64 * 1024 * 1024


class Refused(MachineError):
    """A request the machine turns down; ``code`` is the protocol error name."""

    def __init__(self, message: str, *, code: ErrorCode):
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class CourseDone:
    name: str
    course: int
    courses: int
    pass_: int
    passes: int
    carriers: tuple[str, ...]


@dataclass(frozen=True)
class JobFault:
    code: ErrorCode
    reason: str
    course: int


@dataclass(frozen=True)
class JobDone:
    name: str
    courses: int


MachineEvent = CourseDone | JobFault | JobDone


@dataclass(frozen=True)
class MachineStatus:
    state: str
    file: str  # the selected program ("" if none)
    course: int  # courses completed
    courses: int
    pass_: int  # passes completed
    passes: int
    carriers: tuple[str, ...]
    fault_code: int = 0
    fault_reason: str = ""
    fault_course: int = 0


#: ``BedError.rule`` -> the machine-fault code reported for it.
_RULE_FAULTS = {
    "transfer": ErrorCode.TRANSFER_MISALIGNED,
    "rack": ErrorCode.RACK_LIMIT,
    "stack": ErrorCode.TOO_MANY_LOOPS,
    "drop": ErrorCode.LOOP_DROPPED,
}
#: Rules that hold several kinds of error: words of the message -> code.
_WORD_FAULTS = (
    ("is not in", ErrorCode.NO_YARN),
    ("slider to slider", ErrorCode.TRANSFER_MISALIGNED),
    ("outside the bed", ErrorCode.WIDER_THAN_BED),
)


def fault_code(exc: Exception) -> ErrorCode:
    """The protocol code for a virtual-bed error; ``MACHINE_RULE`` for the rules outside the
    named classes (hook, direction, slider, carrier handling ...)."""
    code = _RULE_FAULTS.get(getattr(exc, "rule", ""))
    if code is not None:
        return code
    text = str(exc)
    return next((code for words, code in _WORD_FAULTS if words in text), ErrorCode.MACHINE_RULE)


class KnitJob:
    """One run of a program on a fresh bed, pass by pass."""

    def __init__(self, name: str, program: Program, profile: MachineProfile):
        from planner.knitout.bed import VirtualBed  # the scheduler's bed: the one bed model

        self.name = name
        self.passes: list[Pass] = split_passes(program)
        self.courses = course_count(self.passes)
        self.bed = VirtualBed(profile, source=name)
        self.next = 0  # index of the next pass to knit
        self.course = 0  # courses completed
        self.carriers: tuple[str, ...] = ()
        self.hung = 0  # loops on the needles before this run knitted (a resume on a fresh bed)

    @property
    def done(self) -> bool:
        return self.next >= len(self.passes)

    def knit_pass(self) -> Pass:
        """Execute the next pass on the bed (``BedError`` propagates, pass not counted)."""
        p = self.passes[self.next]
        for ins in p.instructions:
            self.bed.execute(ins)
        self.next += 1
        if p.course:
            self.course = p.course
            self.carriers = p.carriers
        return p

    def skip_to(self, course: int) -> None:
        """Knit silently up to the start of ``course`` (1-based) so the bed holds its state;
        the loops made meanwhile are what an operator would hang back on the needles, so they
        are not counted as knitted (``hung``)."""
        while not self.done and self.course < course - 1:
            self.knit_pass()
        self.hung = len(self.bed.fabric.loops)

    def rewind_to(self, course: int) -> None:
        """Continue on this bed at the first pass after course ``course - 1``: what the needles
        hold is what the stopped job left, so a resume at the wrong course shows in the fabric
        (courses knitted twice, or missing)."""
        self.next = 0
        for i, p in enumerate(self.passes):
            if p.course and p.course < course:
                self.next = i + 1
        self.course = course - 1


class SimulatedMachine:
    """The machine model; every request method raises ``Refused`` with a protocol code."""

    def __init__(self, profile: MachineProfile | None = None, *, store: str | Path | None = None,
                 speed: float | None = None, yarn_break_at: int | None = None,
                 capacity: int = CAPACITY, firmware: str = FIRMWARE,
                 fabric_out: str | Path | None = None, journal: str | Path | None = None,
                 clock: Callable[[], float] = time.monotonic):
        if speed is not None and speed <= 0:
            raise ValueError(f"speed must be > 0 passes per second (or None), got {speed}")
        self.profile = profile or MachineProfile()
        self.files = FileStore(capacity, Path(store) if store is not None else None)
        self.speed = speed
        self.firmware = firmware
        self.fabric_out = Path(fabric_out) if fabric_out is not None else None
        self.journal = Path(journal) if journal is not None else None
        self.clock = clock
        self.shop = ShopFaults(yarn_break_at=yarn_break_at)
        self.jammed = False  # a jam stops START and RESUME until an operator CLEAR
        self.stopped: KnitJob | None = None  # the last job that stopped before its end
        self.state = "idle"
        self.selected = ""
        self.programs: dict[str, Program] = {}
        self.job: KnitJob | None = None
        self.fault: JobFault | None = None
        self.boots = 1
        self._credit = 0.0
        self._last = clock()

    # -- files -------------------------------------------------------------------------------
    def begin_upload(self, name: str, size: int, sha256: str) -> int:
        return self._store(self.files.begin, name, size, sha256)

    def write_chunk(self, name: str, offset: int, data: bytes) -> int:
        return self._store(self.files.write, name, offset, data)

    def verify(self, name: str) -> tuple[int, str]:
        return self._store(self.files.verify, name)

    def commit(self, name: str, sha256: str) -> bool:
        """Validate, keep and select the file; False if it was already committed (a repeat)."""
        part = self.files.partials.get(name)
        if part is not None:
            size, got = self.files.verify(name)
            if size == part.size and got == sha256:
                try:
                    check_container(name, bytes(part.data), self.profile)
                except ProgramRejected as exc:
                    self.files.discard(name)
                    raise Refused(str(exc), code=exc.code) from None
        _, new = self._store(self.files.commit, name, sha256)
        if new:
            self.programs.pop(name, None)  # a new version replaces the decoded one
        if self.state in ("idle", "ready", "finished", "fault"):
            self.selected = name
            self.state = "ready"
            self.fault = None
        return new

    def _store(self, fn, *args):
        try:
            return fn(*args)
        except StoreError as exc:
            raise Refused(str(exc), code=exc.code) from None

    # -- job control -------------------------------------------------------------------------
    def start(self, name: str = "", from_course: int = 0) -> None:
        name = name or self.selected
        if self.state in ("knitting", "paused"):
            raise Refused(f"already {self.state} {self.selected}; abort it first",
                          code=ErrorCode.WRONG_STATE)
        if not name or name not in self.files.files:
            have = ", ".join(sorted(self.files.files)) or "none"
            raise Refused(f"no program {name!r} in machine memory (have: {have}); upload and "
                          "commit it first", code=ErrorCode.NO_FILE)
        self._refuse_if_jammed("start")
        job = KnitJob(name, self._program(name), self.profile)
        if not 0 <= from_course <= max(job.courses, 1):
            raise Refused(f"cannot start {name} at course {from_course}: it has {job.courses} "
                          "courses", code=ErrorCode.BAD_START_COURSE)
        stopped = self.stopped
        self.stopped = None
        if from_course > 1 and stopped is not None and stopped.name == name:
            # the needles still hold what the stopped job left: continue on that bed
            stopped.rewind_to(from_course)
            self.selected, self.job, self.fault = name, stopped, None
            self.state = "knitting"
            self._credit, self._last = 0.0, self.clock()
            self._note("start", from_course=from_course, resumed=True)
            return
        self.selected, self.job, self.fault = name, job, None
        if from_course > 1:
            try:
                job.skip_to(from_course)
            except KnitStationError as exc:
                self.state = "fault"
                self.fault = JobFault(fault_code(exc), str(exc), job.course + 1)
                raise Refused(f"cannot reach course {from_course}: {exc}",
                              code=self.fault.code) from None
        self.state = "knitting"
        self._credit, self._last = 0.0, self.clock()
        self._note("start", from_course=max(from_course, 1))

    def _note(self, event: str, **fields: object) -> None:
        """One JSON line in the journal: what the machine did, for tests and benchmarks to
        compare with what a host believes (an independent record of every job run)."""
        if self.journal is None:
            return
        held = self.files.files.get(self.selected)
        line = {"event": event, "file": self.selected,
                "sha256": held.sha256 if held is not None else "", **fields}
        with open(self.journal, "a", encoding="utf-8") as f:
            f.write(json.dumps(line) + "\n")

    def _program(self, name: str) -> Program:
        """The decoded program of a committed file (decoded once, on its first start)."""
        if name not in self.programs:
            try:
                self.programs[name] = load_program(name, self.files.files[name].data,
                                                   self.profile)
            except ProgramRejected as exc:
                raise Refused(str(exc), code=exc.code) from None
        return self.programs[name]

    def pause(self) -> None:
        self._require({"knitting"}, "pause")
        self.state = "paused"

    def _refuse_if_jammed(self, action: str) -> None:
        if self.jammed:
            raise Refused(f"cannot {action}: the carriage is jammed; clear it first "
                          "(knit-station machine clear)", code=ErrorCode.JAM)

    def clear(self) -> None:
        """The operator cleared a jam (CLEAR); the job stays stopped until started again."""
        if not self.jammed:
            raise Refused("cannot clear: nothing is jammed", code=ErrorCode.WRONG_STATE)
        self.jammed = False

    def resume(self) -> None:
        self._refuse_if_jammed("resume")
        self._require({"paused"}, "resume")
        self.state = "knitting"
        self._last = self.clock()

    def abort(self) -> None:
        self._require({"knitting", "paused", "fault", "finished"}, "abort")
        if self.job is not None and not self.job.done:
            self.stopped = self.job  # its loops stay on the needles for a resume
        self.job = None
        self.fault = None
        self.state = "ready" if self.selected else "idle"

    def _require(self, states: set[str], action: str) -> None:
        if self.state not in states:
            raise Refused(f"cannot {action}: the machine is {self.state}",
                          code=ErrorCode.WRONG_STATE)

    def status(self) -> MachineStatus:
        job = self.job
        fault = self.fault
        return MachineStatus(
            state=self.state, file=self.selected,
            course=job.course if job else 0, courses=job.courses if job else 0,
            pass_=job.next if job else 0, passes=len(job.passes) if job else 0,
            carriers=job.carriers if job else (),
            fault_code=int(fault.code) if fault else 0, fault_reason=fault.reason if fault else "",
            fault_course=fault.course if fault else 0,
        )

    @property
    def yarn_break_at(self) -> int | None:
        return self.shop.yarn_break_at

    def reboot(self) -> None:
        """Power cycle: the job and the selection are lost; durable files and acked bytes stay.

        A job that was running is reported as a REBOOTED fault code (the machine is idle)."""
        job, running = self.job, self.state in ("knitting", "paused")
        self.fault = None
        if running and job is not None:
            course = job.course + 1
            self.fault = JobFault(ErrorCode.REBOOTED, f"the machine restarted during course "
                                  f"{course} of {job.name}; the job was lost", course)
        self.job, self.selected, self.state = None, "", "idle"
        self.stopped = None  # power lost: the machine forgets what the needles hold
        self.boots += 1

    # -- knitting ----------------------------------------------------------------------------
    def tick(self) -> list[MachineEvent]:
        """Knit the passes that are due now; returns what happened, in order."""
        now = self.clock()
        job = self.job
        if self.state != "knitting" or job is None:
            self._last = now
            return []
        if self.speed is None:
            budget = BATCH
        else:
            self._credit += (now - self._last) * self.speed
            budget = int(self._credit)
            self._credit -= budget
        self._last = now
        events: list[MachineEvent] = []
        for _ in range(budget):
            if job.done:
                break
            p = job.passes[job.next]
            shop = self.shop.before(p)
            if shop is not None:
                if shop.drop_needle:
                    self._drop_a_stitch(job)
                self.jammed = shop.code == ErrorCode.JAM
                return events + [self._stop(shop.code, shop.reason, shop.course)]
            formed = len(job.bed.fabric.loops)
            try:
                job.knit_pass()
            except KnitStationError as exc:
                return events + [self._stop(fault_code(exc), str(exc),
                                                 job.course + 1)]
            out = self.shop.used(p.carriers, len(job.bed.fabric.loops) - formed, p)
            if out is not None:
                if p.course:
                    events.append(CourseDone(job.name, p.course, job.courses, job.next,
                                             len(job.passes), p.carriers))
                return events + [self._stop(out.code, out.reason, out.course)]
            if p.course:
                events.append(CourseDone(job.name, p.course, job.courses, job.next,
                                         len(job.passes), p.carriers))
        if job.done:
            self.state = "finished"
            self._write_fabric()
            self._note("finished", course=job.course, courses=job.courses)
            events.append(JobDone(job.name, job.courses))
        return events

    @staticmethod
    def _drop_a_stitch(job: KnitJob) -> None:
        """A loop falls off the middle live needle (the fabric records the drop)."""
        live = job.bed.live_needles()
        if live:
            job.bed.lose_loops(live[len(live) // 2])

    def _stop(self, code: ErrorCode, reason: str, course: int) -> JobFault:
        self.state = "fault"
        self.stopped = self.job
        self.fault = JobFault(code, reason, course)
        self._write_fabric()
        self._note("fault", code=int(code), course=course, reason=reason)
        return self.fault

    def fabric(self):
        """The fabric the current (or last) job made on the bed, or ``None``."""
        return self.job.bed.fabric if self.job is not None else None

    def _write_fabric(self) -> None:
        if self.fabric_out is not None and self.job is not None:
            write_fabric(self.job.bed.fabric, self.fabric_out, hung=self.job.hung)


def write_fabric(fabric, path: str | Path, hung: int = 0) -> None:
    """The fabric as JSON: loops (id, needle, carriers, kind, parents, line, pass) and drops.
    ``hung``: the first loops were on the needles before this machine knitted (a resume on a
    fresh bed); they are left out, so the file shows only what was knitted."""
    loops = [{**asdict(loop), "needle": str(loop.needle)} for loop in fabric.loops[hung:]]
    drops = [{**asdict(d), "needle": str(d.needle)} for d in fabric.drops]
    doc = {"loops": loops, "drops": drops, "passes": fabric.passes, "hung_loops": hung,
           "transfers": fabric.transfers, "max_abs_rack": fabric.max_abs_rack}
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    tmp.replace(p)
