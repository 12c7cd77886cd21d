"""``queue export`` / ``queue import``: a whole queue as JSON lines, to move between engines.

One line per record, in this order: a header (``kind: "knit-station-queue"``, the schema
version, where from), every job with its state history (every column, JSON columns as
objects), the settings (paused, pause reason) and the log. Stations and the last machine
status are live state, not exported. The job folders are not in the file: they stay under the
data root (a shop's shared folder), and import says which ones it cannot find there.

Import runs in one transaction: any bad line (not JSON, an unknown kind or column, a state
that does not exist, a job id already in the target) is a one-line error naming the line, and
nothing is imported. Jobs keep their ids (their folders are named by them).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.errors import InputError
from station.jobs import JobState
from station.queue.schema import SCHEMA_VERSION

if TYPE_CHECKING:
    from station.queue.store import JobQueue

HEADER = "knit-station-queue"
_JSON_COLUMNS = ("params", "artefacts", "stats", "hashes")


@dataclass(frozen=True)
class ImportReport:
    jobs: int
    changes: int
    log: int
    missing_folders: list[str]


def _table(tx, table: str, order: str) -> Iterator[dict]:
    cur = tx.execute(f"SELECT * FROM {table} ORDER BY {order}")
    names = [d[0] for d in cur.description]
    for row in cur.fetchall():
        yield dict(zip(names, row, strict=True))


def export_lines(queue: JobQueue) -> Iterator[str]:
    """The queue as JSON lines (a consistent snapshot: one read transaction)."""
    with queue._db.write() as tx:  # a transaction gives one snapshot of all tables
        yield json.dumps({"kind": HEADER, "schema": SCHEMA_VERSION, "engine": queue.engine,
                          "from": queue.url.shown})
        history: dict[int, list[dict]] = {}
        for ch in _table(tx, "state_changes", "id"):
            history.setdefault(ch["job_id"], []).append(
                {k: ch[k] for k in ("at", "old", "new", "reason", "station")})
        for job in _table(tx, "jobs", "id"):
            for key in _JSON_COLUMNS:
                job[key] = json.loads(job[key])
            yield json.dumps({"kind": "job", **job, "history": history.get(job["id"], [])})
        for s in _table(tx, "settings", "key"):
            yield json.dumps({"kind": "setting", **s})
        for e in _table(tx, "log", "id"):
            e.pop("id")
            yield json.dumps({"kind": "log", **e})


def import_lines(queue: JobQueue, lines: Iterable[str], source: str) -> ImportReport:
    """Add the records of an export to ``queue`` (all or nothing)."""
    records = list(_parse(lines, source))
    if not records or records[0][1].get("kind") != HEADER:
        raise InputError(f"{source}:1: not a knit-station queue export (first line must be "
                         f'{{"kind": "{HEADER}", ...}}); make one with `knit-station queue '
                         "export`")
    schema = records[0][1].get("schema")
    if not isinstance(schema, int) or schema > SCHEMA_VERSION:
        raise InputError(f"{source}:1: export of schema version {schema!r}, this knit-station "
                         f"knows up to {SCHEMA_VERSION}; import it with a newer knit-station")
    jobs = changes = logs = 0
    missing: list[str] = []
    with queue._write() as tx:
        columns = {"jobs": _columns(tx, "jobs"), "log": _columns(tx, "log")}
        for number, rec in records[1:]:
            kind = rec.pop("kind", None)
            where = f"{source}:{number}"
            if kind == "job":
                history = rec.pop("history", [])
                _insert_job(tx, queue, rec, columns["jobs"], where)
                for ch in history:
                    _insert(tx, "state_changes", {"job_id": rec["id"], **ch},
                            {"job_id", "at", "old", "new", "reason", "station"}, where)
                    changes += 1
                jobs += 1
                if not (queue.data_root / "jobs" / str(rec["folder"])).is_dir():
                    missing.append(str(rec["folder"]))
            elif kind == "setting":
                tx.execute("INSERT INTO settings (key, value) VALUES (?, ?) ON CONFLICT(key) "
                           "DO UPDATE SET value = excluded.value",
                           (str(rec.get("key")), str(rec.get("value"))))
            elif kind == "log":
                _insert(tx, "log", rec, columns["log"] - {"id"}, where)
                logs += 1
            else:
                raise InputError(f"{where}: unknown record kind {kind!r} (job, setting, log)")
        queue._db.reset_ids(tx, "jobs")
    return ImportReport(jobs, changes, logs, missing)


def _parse(lines: Iterable[str], source: str) -> Iterator[tuple[int, dict]]:
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{source}:{number}: not JSON ({exc.msg} at column {exc.colno})"
                             ) from None
        if not isinstance(rec, dict):
            raise InputError(f"{source}:{number}: a record must be a JSON object")
        yield number, rec


def _columns(tx, table: str) -> set[str]:
    cur = tx.execute(f"SELECT * FROM {table} WHERE 1 = 0")
    return {d[0] for d in cur.description}


def _insert_job(tx, queue: JobQueue, rec: dict, columns: set[str], where: str) -> None:
    job_id = rec.get("id")
    if isinstance(job_id, bool) or not isinstance(job_id, int):
        raise InputError(f"{where}: job id {job_id!r} must be a whole number")
    try:
        JobState(rec.get("state"))
    except ValueError:
        raise InputError(f"{where}: job {job_id}: unknown state {rec.get('state')!r}") from None
    if tx.execute("SELECT 1 FROM jobs WHERE id = ? OR folder = ?",
                  (job_id, str(rec.get("folder")))).fetchone():
        raise InputError(f"{where}: job {job_id} ({rec.get('folder')}) is already in "
                         f"{queue.url.shown}; import into an empty queue")
    for key in _JSON_COLUMNS:
        if key in rec:
            rec[key] = json.dumps(rec[key])
    _insert(tx, "jobs", rec, columns, where)


def _insert(tx, table: str, rec: dict, allowed: set[str], where: str) -> None:
    unknown = set(rec) - allowed
    if unknown:
        raise InputError(f"{where}: unknown {table} column(s) {', '.join(sorted(unknown))}")
    names = list(rec)
    try:
        tx.execute(f"INSERT INTO {table} ({', '.join(names)}) VALUES "
                   f"({', '.join('?' * len(names))})", [rec[n] for n in names])
    except Exception as exc:  # a constraint of the schema (NOT NULL, a type): say which line
        if not _is_data_error(exc):
            raise
        raise InputError(f"{where}: {table} record refused by the database: "
                         f"{str(exc).splitlines()[0]}") from None


def _is_data_error(exc: Exception) -> bool:
    import sqlite3

    if isinstance(exc, sqlite3.IntegrityError | sqlite3.InterfaceError):
        return True
    try:
        import psycopg
    except ImportError:
        return False
    return isinstance(exc, psycopg.errors.DataError | psycopg.errors.IntegrityError |
                      psycopg.ProgrammingError)
