"""``JobQueue``: the one module that writes the queue database.

Order: higher ``priority`` first, then lower ``position`` (the order jobs were added or moved
to). Every state change is a compare-and-set inside ``BEGIN IMMEDIATE``: it names the state the
caller expects, so two processes racing for the same job cannot both win, and an operator's
cancel is seen by the worker as a failed compare on its next step. Each change is appended to
``state_changes`` with its time and reason in the same transaction.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

from planner.errors import InputError
from planner.pipeline import PlanParams
from station.jobs import (
    HELD_BY_WORKER,
    RUNNABLE,
    Job,
    JobState,
    JobStateError,
    StateChange,
    check_transition,
    job_folder_name,
    params_from_dict,
    params_to_dict,
    resolve_job_folder,
)
from station.jobs.folders import check_job_name
from station.jobs.state import CANCELLABLE, RETRYABLE
from station.queue.schema import migrate

DB_NAME = "queue.sqlite3"


class JobNotFound(InputError):
    """No job with that id in this queue."""


@dataclass(frozen=True)
class LogEntry:
    id: int
    at: float
    level: str  # "info" | "warning" | "error"
    source: str  # "worker", "queue", "machine", "ui", ...
    job_id: int | None
    message: str


_COLUMNS = ("id, name, folder, mesh, params, profile, state, reason, priority, position, copies, "
            "copies_done, start_course, last_course, total_courses, created, updated, artefacts, "
            "stats")
_ORDER = "ORDER BY priority DESC, position ASC, id ASC"


def _job(row: tuple) -> Job:
    (id_, name, folder, mesh, params, profile, state, reason, priority, position, copies,
     copies_done, start_course, last_course, total_courses, created, updated, artefacts,
     stats) = row
    return Job(id=id_, name=name, folder=folder, mesh=mesh,
               params=params_from_dict(json.loads(params)), profile=profile,
               state=JobState(state), reason=reason, priority=priority, position=position,
               copies=copies, copies_done=copies_done, start_course=start_course,
               last_course=last_course, total_courses=total_courses, created=created,
               updated=updated, artefacts=json.loads(artefacts), stats=json.loads(stats))


class JobQueue:
    """The queue of one data root: ``<root>/queue.sqlite3`` and the folders ``<root>/jobs/*``.

    Safe to share between threads of one process (one connection behind a lock) and between
    processes (each opens its own ``JobQueue``).
    """

    def __init__(self, data_root: str | Path, *, clock=time.time):
        self.data_root = Path(data_root).expanduser().resolve()
        self.path = self.data_root / DB_NAME
        self._clock = clock
        try:
            (self.data_root / "jobs").mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"data root {self.data_root}: cannot create it: {exc.strerror}; "
                             "set data_root in the config to a writable folder") from None
        self._lock = threading.RLock()
        self._writes = 0
        try:
            self._conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None,
                                         check_same_thread=False)
            self._conn.execute("PRAGMA journal_mode = WAL")
            self._conn.execute("PRAGMA synchronous = FULL")
            self._conn.execute("PRAGMA busy_timeout = 30000")
            self._conn.execute("PRAGMA foreign_keys = ON")
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a usable queue database ({exc}); move it away "
                             "or point data_root elsewhere") from None
        migrate(self._conn, str(self.path))

    # -- plumbing -----------------------------------------------------------------------------

    def close(self) -> None:
        with self._lock:
            self._conn.close()

    def __enter__(self) -> JobQueue:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                yield self._conn
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise
            self._conn.execute("COMMIT")
            self._writes += 1

    def change_mark(self) -> tuple[int, int]:
        """Changes as a cheap comparable value: SQLite's ``data_version`` (bumped by every
        commit of another connection, in this process or another) and this connection's own
        commit count. Equal marks: nothing in the database changed in between."""
        with self._lock:
            return self._conn.execute("PRAGMA data_version").fetchone()[0], self._writes

    def jobs_mark(self) -> tuple:
        """The job list's state as a cheap comparable value (count, last update, ids in queue
        order): equal marks mean ``jobs()`` would return the same list."""
        return tuple(self._read(f"SELECT count(*), max(updated), group_concat(id) FROM "
                                f"(SELECT id, updated FROM jobs {_ORDER})")[0])

    def _read(self, sql: str, args: Iterable = ()) -> list[tuple]:
        with self._lock:
            return self._conn.execute(sql, tuple(args)).fetchall()

    def _row(self, conn: sqlite3.Connection, job_id: int) -> Job:
        row = conn.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ?", (job_id,)).fetchone()
        if row is None:
            raise JobNotFound(f"no job {job_id} in {self.path} (see `knit-station queue list`)")
        return _job(row)

    def _record(self, conn: sqlite3.Connection, job_id: int, old: JobState | None,
                new: JobState, reason: str) -> None:
        conn.execute("INSERT INTO state_changes (job_id, at, old, new, reason) "
                     "VALUES (?, ?, ?, ?, ?)",
                     (job_id, self._clock(), old.value if old else None, new.value, reason))

    # -- jobs ---------------------------------------------------------------------------------

    def folder(self, job: Job) -> Path:
        """Absolute path of the job's folder (checked to be inside the data root)."""
        return resolve_job_folder(self.data_root, job.folder)

    def add(self, mesh: str | Path, *, name: str | None = None, params: PlanParams | None = None,
            profile: str | Path | None = None, copies: int = 1, priority: int = 0) -> Job:
        """Queue a job: copies the mesh, the profile and the constraints file (if any) into a
        new job folder, state ``queued``. The stored parameters name the copies, so the job
        does not depend on files outside its folder."""
        mesh = Path(mesh)
        params = params or PlanParams(start=(0,), end=(1,))
        profile = profile if profile is not None else params.profile
        inputs = [("mesh", "mesh" + mesh.suffix.lower(), mesh)]
        if profile is not None:
            inputs.append(("machine profile", "profile.toml", Path(profile)))
        if params.constraints is not None:
            inputs.append(("constraints", "constraints.toml", Path(params.constraints)))
        copies_in = {target: src for _, target, src in inputs}
        for what, _, src in inputs:
            if not src.is_file():
                raise InputError(f"{src}: no such {what} file"
                                 + ("; give the path of an OBJ/PLY/STL/OFF" if what == "mesh"
                                    else ""))
        if copies < 1:
            raise InputError(f"copies = {copies}: must be at least 1")
        name = check_job_name(name if name is not None else mesh.stem)
        stored = replace(params, profile=None, constraints="constraints.toml"
                         if params.constraints is not None else None)
        now = self._clock()
        with self._write() as conn:
            position = conn.execute("SELECT COALESCE(MAX(position), 0) + 1 FROM jobs").fetchone()[0]
            cur = conn.execute(
                "INSERT INTO jobs (name, folder, mesh, params, profile, state, reason, priority, "
                "position, copies, created, updated) VALUES (?, '', ?, ?, ?, 'queued', ?, ?, ?, "
                "?, ?, ?)",
                (name, "mesh" + mesh.suffix.lower(), json.dumps(params_to_dict(stored)),
                 "profile.toml" if profile is not None else None, "added", priority, position,
                 copies, now, now))
            job_id = cur.lastrowid
            folder = job_folder_name(job_id, name)
            conn.execute("UPDATE jobs SET folder = ? WHERE id = ?", (folder, job_id))
            path = resolve_job_folder(self.data_root, folder)
            # The files are copied inside the transaction: if copying fails the row is rolled
            # back, so there is never a queued job without its inputs.
            path.mkdir(parents=True, exist_ok=False)
            try:
                for target, src in copies_in.items():
                    shutil.copyfile(src, path / target)
            except OSError as exc:
                shutil.rmtree(path, ignore_errors=True)
                raise InputError(f"{exc.filename}: cannot copy into {path}: "
                                 f"{exc.strerror}") from None
            self._record(conn, job_id, None, JobState.QUEUED, f"added from {mesh}")
            return self._row(conn, job_id)

    def get(self, job_id: int) -> Job:
        with self._lock:
            return self._row(self._conn, job_id)

    def jobs(self, states: Iterable[JobState] | None = None) -> list[Job]:
        """All jobs (or those in ``states``) in queue order."""
        rows = self._read(f"SELECT {_COLUMNS} FROM jobs {_ORDER}")
        wanted = set(states) if states is not None else None
        return [j for j in map(_job, rows) if wanted is None or j.state in wanted]

    def history(self, job_id: int) -> list[StateChange]:
        rows = self._read("SELECT job_id, at, old, new, reason FROM state_changes "
                          "WHERE job_id = ? ORDER BY id", (job_id,))
        return [StateChange(r[0], r[1], JobState(r[2]) if r[2] else None, JobState(r[3]), r[4])
                for r in rows]

    def transition(self, job_id: int, new: JobState, reason: str, *,
                   expect: JobState | Iterable[JobState] | None = None, **fields) -> Job:
        """Move a job to ``new`` if it is in ``expect`` (any state allowed by the table when
        ``expect`` is None); ``fields`` updates columns in the same transaction."""
        expected = ({expect} if isinstance(expect, JobState) else set(expect)) if expect else None
        with self._write() as conn:
            job = self._row(conn, job_id)
            if expected is not None and job.state not in expected:
                names = "/".join(sorted(s.value for s in expected))
                raise JobStateError(f"job {job_id}: is {job.state.value}, expected {names} "
                                    f"(changed by someone else: {job.reason})")
            check_transition(job_id, job.state, new)
            self._update(conn, job_id, state=new.value, reason=reason, **fields)
            self._record(conn, job_id, job.state, new, reason)
            return self._row(conn, job_id)

    def update(self, job_id: int, *, expect: JobState | None = None, **fields) -> Job:
        """Change columns without a state change (progress, artefacts, stats)."""
        with self._write() as conn:
            job = self._row(conn, job_id)
            if expect is not None and job.state != expect:
                raise JobStateError(f"job {job_id}: is {job.state.value}, expected "
                                    f"{expect.value} ({job.reason})")
            self._update(conn, job_id, **fields)
            return self._row(conn, job_id)

    _UPDATABLE = {"state", "reason", "priority", "position", "copies", "copies_done",
                  "start_course", "last_course", "total_courses", "artefacts", "stats"}

    def _update(self, conn: sqlite3.Connection, job_id: int, **fields) -> None:
        bad = set(fields) - self._UPDATABLE
        if bad:
            raise ValueError(f"not updatable job columns: {', '.join(sorted(bad))}")
        for key in ("artefacts", "stats"):
            if key in fields:
                fields[key] = json.dumps(fields[key])
        fields["updated"] = self._clock()
        sets = ", ".join(f"{k} = ?" for k in fields)
        conn.execute(f"UPDATE jobs SET {sets} WHERE id = ?", (*fields.values(), job_id))

    # -- operator actions ---------------------------------------------------------------------

    def cancel(self, job_id: int, reason: str = "cancelled by the operator") -> Job:
        job = self.get(job_id)
        if job.state not in CANCELLABLE:
            raise JobStateError(f"job {job_id}: is {job.state.value}, cannot be cancelled "
                                f"(only {', '.join(sorted(s.value for s in CANCELLABLE))})")
        return self.transition(job_id, JobState.CANCELLED, reason, expect=job.state)

    def retry(self, job_id: int, *, from_course: int | None = None, replan: bool = False) -> Job:
        """Put a failed / cancelled / interrupted job back in line.

        With its ``.dat`` still in the folder (and ``replan`` false) it goes to ``planned`` and
        knits again from ``from_course`` (default: the start); otherwise it is planned again.
        """
        job = self.get(job_id)
        if job.state not in RETRYABLE:
            raise JobStateError(f"job {job_id}: is {job.state.value}; only failed, cancelled or "
                                "interrupted jobs can be retried")
        course = 0 if from_course is None else from_course
        if course < 0 or (job.total_courses and course >= job.total_courses):
            raise InputError(f"job {job_id}: from course {course} is outside 0.."
                             f"{max(job.total_courses - 1, 0)}")
        dat = job.artefacts.get("dat")
        has_dat = dat is not None and (self.folder(job) / dat).is_file()
        if from_course and (replan or not has_dat):
            raise InputError(f"job {job_id}: cannot restart from course {course}: it has no "
                             ".dat to knit (it must be planned again, from course 0)")
        new = JobState.PLANNED if has_dat and not replan else JobState.QUEUED
        why = f"retry by the operator from course {course}" if new is JobState.PLANNED else \
            "retry by the operator: plan again"
        return self.transition(job_id, new, why, expect=job.state, start_course=course,
                               last_course=course)

    def move(self, job_id: int, offset: int) -> Job:
        """Move a job ``offset`` places up (negative) or down among jobs of its priority."""
        with self._write() as conn:
            job = self._row(conn, job_id)
            rows = conn.execute("SELECT id, position FROM jobs WHERE priority = ? "
                                "ORDER BY position, id", (job.priority,)).fetchall()
            ids = [r[0] for r in rows]
            i = ids.index(job_id)
            j = max(0, min(len(ids) - 1, i + offset))
            ids.insert(j, ids.pop(i))
            # reuse the same set of positions, so jobs of other priorities keep theirs
            for pos, jid in zip(sorted(r[1] for r in rows), ids, strict=True):
                conn.execute("UPDATE jobs SET position = ? WHERE id = ?", (pos, jid))
            return self._row(conn, job_id)

    def set_priority(self, job_id: int, priority: int) -> Job:
        return self.update(job_id, priority=int(priority))

    def set_copies(self, job_id: int, copies: int) -> Job:
        job = self.get(job_id)
        if copies < max(1, job.copies_done):
            raise InputError(f"job {job_id}: copies = {copies} must be at least "
                             f"{max(1, job.copies_done)} (copies already knitted)")
        return self.update(job_id, copies=copies)

    EDITABLE = frozenset({JobState.QUEUED}) | RETRYABLE

    def edit_params(self, job_id: int, params: PlanParams) -> Job:
        """New plan parameters for a job not yet planned (queued) or one that ended (failed,
        cancelled, interrupted: it goes back to ``queued`` and is planned again)."""
        with self._write() as conn:
            job = self._row(conn, job_id)
            if job.state not in self.EDITABLE:
                raise JobStateError(f"job {job_id}: is {job.state.value}; only queued, failed, "
                                    "cancelled or interrupted jobs can be edited")
            conn.execute("UPDATE jobs SET params = ?, updated = ? WHERE id = ?",
                         (json.dumps(params_to_dict(params)), self._clock(), job_id))
            if job.state is not JobState.QUEUED:
                why = "parameters edited by the operator: plan again"
                check_transition(job_id, job.state, JobState.QUEUED)
                self._update(conn, job_id, state=JobState.QUEUED.value, reason=why,
                             start_course=0, last_course=0)
                self._record(conn, job_id, job.state, JobState.QUEUED, why)
            return self._row(conn, job_id)

    def next_runnable(self) -> Job | None:
        """The first job a worker may take (queued or planned), in queue order."""
        for job in self.jobs(RUNNABLE):
            return job
        return None

    def recover_interrupted(self, reason: str) -> list[Job]:
        """Mark every job held by a (dead) worker ``interrupted``; call only while holding the
        worker lock, so no live worker owns them. Keeps ``last_course``."""
        out = []
        with self._write() as conn:
            rows = conn.execute(f"SELECT {_COLUMNS} FROM jobs").fetchall()
            for job in map(_job, rows):
                if job.state in HELD_BY_WORKER:
                    why = f"{reason} (was {job.state.value}"
                    why += f", at course {job.last_course})" if job.state in (
                        JobState.KNITTING, JobState.READY) else ")"
                    self._update(conn, job.id, state=JobState.INTERRUPTED.value, reason=why)
                    self._record(conn, job.id, job.state, JobState.INTERRUPTED, why)
                    out.append(self._row(conn, job.id))
        return out

    # -- queue state, log, machine status ------------------------------------------------------

    def _setting(self, key: str, default: str) -> str:
        rows = self._read("SELECT value FROM settings WHERE key = ?", (key,))
        return rows[0][0] if rows else default

    def _set(self, **values: str) -> None:
        with self._write() as conn:
            for key, value in values.items():
                conn.execute("INSERT INTO settings (key, value) VALUES (?, ?) ON CONFLICT(key) "
                             "DO UPDATE SET value = excluded.value", (key, value))

    @property
    def paused(self) -> bool:
        return self._setting("paused", "0") == "1"

    @property
    def pause_reason(self) -> str:
        return self._setting("pause_reason", "")

    def pause(self, reason: str) -> None:
        self._set(paused="1", pause_reason=reason)
        self.log("queue", f"queue paused: {reason}", level="warning")

    def resume(self, reason: str = "resumed by the operator") -> None:
        self._set(paused="0", pause_reason="")
        self.log("queue", f"queue resumed: {reason}")

    def log(self, source: str, message: str, *, level: str = "info",
            job_id: int | None = None) -> None:
        with self._write() as conn:
            conn.execute("INSERT INTO log (at, level, source, job_id, message) "
                         "VALUES (?, ?, ?, ?, ?)", (self._clock(), level, source, job_id, message))

    def logs(self, after: int = 0, limit: int = 500) -> list[LogEntry]:
        """Log entries with id > ``after`` (oldest first), at most ``limit`` of the newest."""
        rows = self._read("SELECT id, at, level, source, job_id, message FROM log WHERE id > ? "
                          "ORDER BY id DESC LIMIT ?", (after, limit))
        return [LogEntry(*r) for r in reversed(rows)]

    def set_machine_status(self, status: dict) -> None:
        with self._write() as conn:
            conn.execute("INSERT INTO machine_status (id, at, status) VALUES (1, ?, ?) "
                         "ON CONFLICT(id) DO UPDATE SET at = excluded.at, status = excluded.status",
                         (self._clock(), json.dumps(status)))

    MACHINE_REQUESTS = ("pause", "resume", "abort")

    def request_machine(self, action: str, reason: str) -> None:
        """Ask the worker that drives the machine to pause, resume or abort the job it knits
        (the UI and the worker may be different processes: the request goes through here)."""
        if action not in self.MACHINE_REQUESTS:
            raise InputError(f"machine request {action!r}: must be one of "
                             f"{', '.join(self.MACHINE_REQUESTS)}")
        self._set(machine_request=action, machine_request_reason=reason)
        self.log("ui", f"machine {action} requested: {reason}")

    def take_machine_request(self) -> tuple[str, str] | None:
        """The pending machine request ``(action, reason)``, removed; None if there is none."""
        with self._write() as conn:
            rows = dict(conn.execute("SELECT key, value FROM settings WHERE key IN "
                                     "('machine_request', 'machine_request_reason')").fetchall())
            if not rows.get("machine_request"):
                return None
            conn.execute("UPDATE settings SET value = '' WHERE key = 'machine_request'")
            return rows["machine_request"], rows.get("machine_request_reason", "")

    def machine_status(self) -> tuple[float, dict] | None:
        """``(time, status)`` the worker last published, or None if no worker ever ran."""
        rows = self._read("SELECT at, status FROM machine_status WHERE id = 1")
        return (rows[0][0], json.loads(rows[0][1])) if rows else None
