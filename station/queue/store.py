"""``JobQueue``: the one module that writes the queue database (either engine).

Order: higher ``priority`` first, then lower ``position`` (the order jobs were added or moved
to). Every state change is a compare-and-set inside one transaction (SQLite ``BEGIN
IMMEDIATE``; PostgreSQL with the job's row locked): it names the state the caller expects, so
two processes racing for the same job cannot both win, and an operator's cancel is seen by the
worker as a failed compare on its next step. Each change is appended to ``state_changes`` with
its time, reason and station in the same transaction. The engine is chosen by the queue URL
(``station.queue.url``); the job folders are always under ``data_root`` (in a shop, a folder
every station reaches).
"""

from __future__ import annotations

import json
import shutil
import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

from planner.errors import InputError
from planner.params import PlanParams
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
from station.jobs.private import copy_private, make_private_folder
from station.jobs.state import CANCELLABLE, RETRYABLE
from station.queue import stations as st
from station.queue.claim import check_pins, check_station_name, fits_sql
from station.queue.engines import ChangeWatch, open_engine
from station.queue.engines.base import Tx
from station.queue.hashes import file_hash
from station.queue.limits import COPIES, COURSE, PRIORITY, check_range, in_id_range
from station.queue.stations import StationInfo, StationRow
from station.queue.transfer import ImportReport, export_lines, import_lines
from station.queue.url import SQLITE_NAME, parse_queue_url

DB_NAME = SQLITE_NAME
#: what a claim moves a runnable job to
_CLAIMED = {JobState.QUEUED: JobState.PLANNING, JobState.PLANNED: JobState.TRANSFERRING}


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
            "stats, station, pin_station, pin_gauge, pin_needles, pin_carriers, hashes")
_PINS = ("station", "gauge", "needles", "carriers")
_ORDER = "ORDER BY priority DESC, position ASC, id ASC"


def _job(row: tuple) -> Job:
    (id_, name, folder, mesh, params, profile, state, reason, priority, position, copies,
     copies_done, start_course, last_course, total_courses, created, updated, artefacts,
     stats, station, *pins, hashes) = row
    return Job(id=id_, name=name, folder=folder, mesh=mesh,
               params=params_from_dict(json.loads(params)), profile=profile,
               state=JobState(state), reason=reason, priority=priority, position=position,
               copies=copies, copies_done=copies_done, start_course=start_course,
               last_course=last_course, total_courses=total_courses, created=created,
               updated=updated, artefacts=json.loads(artefacts), stats=json.loads(stats),
               station=station, pins={k: v for k, v in zip(_PINS, pins, strict=True)
                                      if v is not None}, hashes=json.loads(hashes))


class JobQueue:
    """The queue of one data root: the database named by ``url`` (default
    ``sqlite:///<root>/queue.sqlite3``) and the folders ``<root>/jobs/*``.

    Safe to share between threads of one process (one connection behind a lock) and between
    processes and stations (each opens its own ``JobQueue``).
    """

    def __init__(self, data_root: str | Path, *, clock=time.time, url: str | None = None):
        self.data_root = Path(data_root).expanduser().resolve()
        self.url = parse_queue_url(url, self.data_root)
        self._clock = clock
        try:
            make_private_folder(self.data_root / "jobs", exist_ok=True)
        except OSError as exc:
            raise InputError(f"data root {self.data_root}: cannot create it: {exc.strerror}; "
                             "set data_root in the config to a writable folder") from None
        self._db = open_engine(self.url)
        #: the SQLite file, or the PostgreSQL URL (without its password), for messages
        self.path: Path | str = Path(self.url.target) if self.url.engine == "sqlite" \
            else self.url.shown
        # change_mark's own watch, opened on first use (a poller's: the UI)
        self._mark_lock = threading.Lock()
        self._mark_watch = None
        self._mark_count = 0

    @property
    def engine(self) -> str:
        """``"sqlite"`` or ``"postgresql"``."""
        return self._db.kind

    # -- plumbing -----------------------------------------------------------------------------

    def close(self) -> None:
        with self._mark_lock:
            if self._mark_watch is not None:
                self._mark_watch.close()
                self._mark_watch = None
        self._db.close()

    def __enter__(self) -> JobQueue:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def watch(self) -> ChangeWatch:
        """A waiter that wakes when anything in the queue changes (push, not poll): on
        PostgreSQL a ``LISTEN`` connection, on SQLite the file's change counter. Each watch
        holds a connection: open one per waiting thread, ``close()`` it when done."""
        return self._db.watch()

    @contextmanager
    def _write(self, topic: str = "queue") -> Iterator[Tx]:
        with self._db.write() as tx:
            self._db.announce(tx, topic)
            yield tx

    def change_mark(self) -> int:
        """Changes as a cheap comparable value for a poller (the UI): a count of the bursts of
        changes one ``watch()`` of this queue has seen, asked without waiting. Equal marks:
        nothing in the queue changed in between (any process, either engine)."""
        with self._mark_lock:
            if self._mark_watch is None:
                self._mark_watch = self.watch()
            if self._mark_watch.wait(0.0):
                self._mark_count += 1
            return self._mark_count

    def jobs_mark(self) -> tuple:
        """The job list's state as a cheap comparable value (count, last update, ids in queue
        order): equal marks mean ``jobs()`` would return the same list."""
        count, updated = self._read("SELECT count(*), max(updated) FROM jobs")[0]
        ids = tuple(r[0] for r in self._read(f"SELECT id FROM jobs {_ORDER}"))
        return count, updated, ids

    def _read(self, sql: str, args: Iterable = ()) -> list[tuple]:
        with self._db.reading() as tx:
            return list(tx.execute(sql, tuple(args)).fetchall())

    def _row(self, conn: Tx, job_id: int, lock: bool = False) -> Job:
        """The job ``job_id``; ``lock``: inside a write that will change it (row lock)."""
        if not in_id_range(job_id):  # the database would refuse to bind it
            raise JobNotFound(f"no job {job_id} in {self.path} (see `knit-station queue list`)")
        row = conn.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ?"
                           + (self._db.for_update if lock else ""), (job_id,)).fetchone()
        if row is None:
            raise JobNotFound(f"no job {job_id} in {self.path} (see `knit-station queue list`)")
        return _job(row)

    def _record(self, conn: Tx, job_id: int, old: JobState | None, new: JobState, reason: str,
                station: str | None = None) -> None:
        conn.execute("INSERT INTO state_changes (job_id, at, old, new, reason, station) "
                     "VALUES (?, ?, ?, ?, ?, ?)",
                     (job_id, self._clock(), old.value if old else None, new.value, reason,
                      station))

    # -- jobs ---------------------------------------------------------------------------------

    def folder(self, job: Job) -> Path:
        """Absolute path of the job's folder (checked to be inside the data root)."""
        return resolve_job_folder(self.data_root, job.folder)

    def add(self, mesh: str | Path, *, name: str | None = None, params: PlanParams | None = None,
            profile: str | Path | None = None, copies: int = 1, priority: int = 0,
            pins: dict[str, str | int] | None = None) -> Job:
        """Queue a job: copies the mesh, the profile and the constraints file (if any) into a
        new job folder, state ``queued``, with their content hashes. The stored parameters
        name the copies, so the job does not depend on files outside its folder. ``pins``
        (``station.queue.claim.check_pins``) limits which stations may claim it."""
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
        check_range(copies, "copies", COPIES)
        check_range(priority, "priority", PRIORITY, "higher runs first")
        pin_values = check_pins(pins or {})
        name = check_job_name(name if name is not None else mesh.stem)
        stored = replace(params, profile=None, constraints="constraints.toml"
                         if params.constraints is not None else None)
        now = self._clock()
        with self._write() as conn:
            position = conn.execute("SELECT COALESCE(MAX(position), 0) + 1 FROM jobs").fetchone()[0]
            job_id = conn.execute(
                "INSERT INTO jobs (name, folder, mesh, params, profile, state, reason, priority, "
                "position, copies, created, updated, pin_station, pin_gauge, pin_needles, "
                "pin_carriers) VALUES (?, ?, ?, ?, ?, 'queued', ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) "
                "RETURNING id",
                (name, f"adding-{uuid.uuid4().hex}", "mesh" + mesh.suffix.lower(),
                 json.dumps(params_to_dict(stored)),
                 "profile.toml" if profile is not None else None, "added", priority, position,
                 copies, now, now, *pin_values)).fetchone()[0]
            folder = job_folder_name(job_id, name)
            conn.execute("UPDATE jobs SET folder = ? WHERE id = ?", (folder, job_id))
            path = resolve_job_folder(self.data_root, folder)
            # The files are copied inside the transaction: if copying fails the row is rolled
            # back, so there is never a queued job without its inputs.
            make_private_folder(path)
            try:
                for target, src in copies_in.items():
                    copy_private(src, path / target)
                hashes = {target: file_hash(path / target) for target in copies_in}
            except OSError as exc:
                shutil.rmtree(path, ignore_errors=True)
                raise InputError(f"{exc.filename}: cannot copy into {path}: "
                                 f"{exc.strerror}") from None
            conn.execute("UPDATE jobs SET hashes = ? WHERE id = ?", (json.dumps(hashes), job_id))
            self._record(conn, job_id, None, JobState.QUEUED, f"added from {mesh}")
            return self._row(conn, job_id)

    def get(self, job_id: int) -> Job:
        with self._db.reading() as tx:
            return self._row(tx, job_id)

    def jobs(self, states: Iterable[JobState] | None = None, *,
             station: str | None = None) -> list[Job]:
        """All jobs (or those in ``states``, held by ``station``) in queue order."""
        where, args = [], []
        if states is not None:
            wanted = sorted(JobState(s).value for s in states)
            if not wanted:
                return []
            where.append(f"state IN ({', '.join('?' * len(wanted))})")
            args += wanted
        if station is not None:
            where.append("station = ?")
            args.append(station)
        cond = f"WHERE {' AND '.join(where)} " if where else ""
        return [_job(r) for r in self._read(f"SELECT {_COLUMNS} FROM jobs {cond}{_ORDER}", args)]

    def history(self, job_id: int) -> list[StateChange]:
        rows = self._read("SELECT job_id, at, old, new, reason, station FROM state_changes "
                          "WHERE job_id = ? ORDER BY id", (job_id,))
        return [StateChange(r[0], r[1], JobState(r[2]) if r[2] else None, JobState(r[3]), r[4],
                            r[5]) for r in rows]

    def transition(self, job_id: int, new: JobState, reason: str, *,
                   expect: JobState | Iterable[JobState] | None = None, **fields) -> Job:
        """Move a job to ``new`` if it is in ``expect`` (any state allowed by the table when
        ``expect`` is None); ``fields`` updates columns in the same transaction."""
        expected = ({expect} if isinstance(expect, JobState) else set(expect)) if expect else None
        with self._write(f"job:{job_id}") as conn:
            job = self._row(conn, job_id, lock=True)
            if expected is not None and job.state not in expected:
                names = "/".join(sorted(s.value for s in expected))
                raise JobStateError(f"job {job_id}: is {job.state.value}, expected {names} "
                                    f"(changed by someone else: {job.reason})")
            check_transition(job_id, job.state, new)
            self._update(conn, job_id, state=new.value, reason=reason, **fields)
            self._record(conn, job_id, job.state, new, reason, fields.get("station", job.station))
            return self._row(conn, job_id)

    def update(self, job_id: int, *, expect: JobState | None = None, **fields) -> Job:
        """Change columns without a state change (progress, artefacts, stats)."""
        with self._write(f"job:{job_id}") as conn:
            job = self._row(conn, job_id, lock=True)
            if expect is not None and job.state != expect:
                raise JobStateError(f"job {job_id}: is {job.state.value}, expected "
                                    f"{expect.value} ({job.reason})")
            self._update(conn, job_id, **fields)
            return self._row(conn, job_id)

    _UPDATABLE = {"state", "reason", "priority", "position", "copies", "copies_done",
                  "start_course", "last_course", "total_courses", "artefacts", "stats",
                  "station", "hashes"}

    def _update(self, conn: Tx, job_id: int, **fields) -> None:
        bad = set(fields) - self._UPDATABLE
        if bad:
            raise ValueError(f"not updatable job columns: {', '.join(sorted(bad))}")
        for key in ("artefacts", "stats", "hashes"):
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
        if from_course is not None:
            check_range(from_course, "from course", COURSE)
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
        with self._write(f"job:{job_id}") as conn:
            job = self._row(conn, job_id, lock=True)
            rows = conn.execute("SELECT id, position FROM jobs WHERE priority = ? "
                                "ORDER BY position, id" + self._db.for_update,
                                (job.priority,)).fetchall()
            ids = [r[0] for r in rows]
            i = ids.index(job_id)
            j = max(0, min(len(ids) - 1, i + offset))
            ids.insert(j, ids.pop(i))
            # reuse the same set of positions, so jobs of other priorities keep theirs
            for pos, jid in zip(sorted(r[1] for r in rows), ids, strict=True):
                conn.execute("UPDATE jobs SET position = ? WHERE id = ?", (pos, jid))
            return self._row(conn, job_id)

    def set_priority(self, job_id: int, priority: int) -> Job:
        return self.update(job_id, priority=check_range(priority, "priority", PRIORITY,
                                                        "higher runs first"))

    def set_copies(self, job_id: int, copies: int) -> Job:
        job = self.get(job_id)
        check_range(copies, "copies", COPIES)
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

    def next_runnable(self, station: StationInfo | None = None) -> Job | None:
        """The first job a worker may take (queued or planned), in queue order; with
        ``station``, the first that station fits (a look only: ``claim`` takes it)."""
        where, args = fits_sql(station)
        rows = self._read(f"SELECT {_COLUMNS} FROM jobs WHERE state IN ('queued', 'planned')"
                          f"{where} {_ORDER} LIMIT 1", args)
        return _job(rows[0]) if rows else None

    def claim(self, station: StationInfo, states: Iterable[JobState] = RUNNABLE) -> Job | None:
        """Take the first job in ``states`` that ``station`` fits, in one transaction: the row
        is selected ``FOR UPDATE SKIP LOCKED`` (PostgreSQL; SQLite holds the file) and moved
        queued -> planning or planned -> transferring with ``station`` set. None if nothing
        fits; two stations claiming at once never get the same job."""
        wanted = sorted(JobState(s).value for s in states)
        if not wanted or set(wanted) - {s.value for s in RUNNABLE}:
            raise ValueError(f"claim: states must be among queued/planned, not {wanted}")
        where, args = fits_sql(station)
        with self._write() as conn:
            row = conn.execute(
                f"SELECT {_COLUMNS} FROM jobs WHERE state IN ({', '.join('?' * len(wanted))})"
                f"{where} {_ORDER} LIMIT 1{self._db.skip_locked}", (*wanted, *args)).fetchone()
            if row is None:
                return None
            job = _job(row)
            new = _CLAIMED[job.state]
            why = f"claimed by station {station.name}" + (
                " to plan" if new is JobState.PLANNING else " to knit")
            self._update(conn, job.id, state=new.value, reason=why, station=station.name)
            self._record(conn, job.id, job.state, new, why, station.name)
            return self._row(conn, job.id)

    def recover_interrupted(self, reason: str, keep: Iterable[int] = (), *,
                            station: str | None = None) -> list[Job]:
        """Mark every job held by a (dead) worker ``interrupted`` except those in ``keep``
        (the new worker follows them); with ``station``, only the jobs that station held (a
        shop: the others belong to live stations). Call only while holding the worker lock or
        the station's registration, so no live worker owns them. Keeps ``last_course``."""
        held = sorted(s.value for s in HELD_BY_WORKER)
        cond = f"state IN ({', '.join('?' * len(held))})" + (
            " AND station = ?" if station is not None else "")
        args = [*held, *([station] if station is not None else [])]
        with self._write() as conn:
            rows = conn.execute(f"SELECT {_COLUMNS} FROM jobs WHERE {cond} ORDER BY id"
                                f"{self._db.for_update}", args).fetchall()
            return [self._interrupt(conn, job, reason)
                    for job in map(_job, rows) if job.id not in set(keep)]

    def _interrupt(self, conn: Tx, job: Job, reason: str) -> Job:
        why = f"{reason} (was {job.state.value}"
        why += f", at course {job.last_course})" if job.state in (
            JobState.KNITTING, JobState.READY) else ")"
        self._update(conn, job.id, state=JobState.INTERRUPTED.value, reason=why)
        self._record(conn, job.id, job.state, JobState.INTERRUPTED, why, job.station)
        return self._row(conn, job.id)

    # -- stations -----------------------------------------------------------------------------

    def register_station(self, info: StationInfo, *, force: bool = False) -> str:
        """Take the name ``info.name`` for this worker run (``StationLiveError`` if another
        live worker has it, unless ``force``); returns the token its heartbeats carry."""
        check_station_name(info.name)
        with self._write(f"station:{info.name}") as conn:
            return st.register(conn, info, self._clock(), self._db.for_update, force)

    def heartbeat(self, name: str, token: str, *, state: str, job_id: int | None = None,
                  course: int | None = None, status: dict | None = None) -> bool:
        """The station is alive (and doing ``state``); False once it lost its lease (another
        station found it silent and interrupted its jobs) or its name was taken over."""
        with self._write(f"station:{name}") as conn:
            return st.beat(conn, name, token, self._clock(), state, job_id, course,
                           status or {})

    def release_station(self, name: str, token: str) -> None:
        """The worker stops cleanly: its name is free at once."""
        with self._write(f"station:{name}") as conn:
            st.release(conn, name, token, self._clock())

    def expire_stations(self) -> list[Job]:
        """Stations silent past their lease become ``lost`` and the jobs they held
        ``interrupted`` (returned); safe to call from every station at once."""
        now = self._clock()
        out: list[Job] = []
        held = sorted(s.value for s in HELD_BY_WORKER)
        with self._write() as conn:
            for name, beat, lease in st.silent(conn, now, self._db.skip_locked):
                st.mark_lost(conn, name)
                rows = conn.execute(
                    f"SELECT {_COLUMNS} FROM jobs WHERE station = ? AND state IN "
                    f"({', '.join('?' * len(held))}) ORDER BY id{self._db.for_update}",
                    (name, *held)).fetchall()
                why = (f"{st.lost_reason(name)}{now - beat:.0f} s (lease {lease:g} s); its "
                       "machine is asked when it comes back, or retry the job")
                out += [self._interrupt(conn, job, why) for job in map(_job, rows)]
        return out

    def export_jsonl(self) -> Iterator[str]:
        """The whole queue as JSON lines (``station.queue.transfer``)."""
        return export_lines(self)

    def import_jsonl(self, lines: Iterable[str], source: str) -> ImportReport:
        """Add an export's jobs, history, settings and log, all or nothing."""
        return import_lines(self, lines, source)

    def stations(self) -> list[StationRow]:
        """Every station that ever registered, by name (``live``: heartbeat within lease)."""
        with self._db.reading() as tx:
            return st.listing(tx, self._clock())

    # -- queue state, log, machine status ------------------------------------------------------

    def _setting(self, key: str, default: str) -> str:
        rows = self._read("SELECT value FROM settings WHERE key = ?", (key,))
        return rows[0][0] if rows else default

    def _set(self, **values: str) -> None:
        with self._write("settings") as conn:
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
        with self._write("log") as conn:
            conn.execute("INSERT INTO log (at, level, source, job_id, message) "
                         "VALUES (?, ?, ?, ?, ?)", (self._clock(), level, source, job_id, message))

    def logs(self, after: int = 0, limit: int = 500) -> list[LogEntry]:
        """Log entries with id > ``after`` (oldest first), at most ``limit`` of the newest."""
        rows = self._read("SELECT id, at, level, source, job_id, message FROM log WHERE id > ? "
                          "ORDER BY id DESC LIMIT ?", (after, limit))
        return [LogEntry(*r) for r in reversed(rows)]

    def set_machine_status(self, status: dict) -> None:
        with self._write("machine") as conn:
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
