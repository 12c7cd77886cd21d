"""Versioned schema of the queue database; ``PRAGMA user_version`` is the applied version.

Each migration takes the database from version ``i`` to ``i + 1`` and runs in one transaction,
so a crash mid-migration leaves the old version intact. A database newer than this code is
refused (an old program must not write rows it does not understand).
"""

from __future__ import annotations

import sqlite3

from planner.errors import InputError


class QueueSchemaError(InputError):
    """The queue database cannot be used by this version (too new, or not a queue database)."""


MIGRATIONS: list[str] = [
    # 0 -> 1: jobs, their state history and queue settings
    """
    CREATE TABLE jobs (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL,
        folder TEXT NOT NULL UNIQUE,
        mesh TEXT NOT NULL,
        params TEXT NOT NULL,
        profile TEXT,
        state TEXT NOT NULL,
        reason TEXT NOT NULL DEFAULT '',
        priority INTEGER NOT NULL DEFAULT 0,
        position INTEGER NOT NULL,
        copies INTEGER NOT NULL DEFAULT 1,
        copies_done INTEGER NOT NULL DEFAULT 0,
        start_course INTEGER NOT NULL DEFAULT 0,
        last_course INTEGER NOT NULL DEFAULT 0,
        total_courses INTEGER NOT NULL DEFAULT 0,
        artefacts TEXT NOT NULL DEFAULT '{}',
        stats TEXT NOT NULL DEFAULT '{}',
        created REAL NOT NULL,
        updated REAL NOT NULL
    );
    CREATE TABLE state_changes (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        job_id INTEGER NOT NULL REFERENCES jobs(id),
        at REAL NOT NULL,
        old TEXT,
        new TEXT NOT NULL,
        reason TEXT NOT NULL
    );
    CREATE INDEX state_changes_job ON state_changes(job_id);
    CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
    """,
    # 1 -> 2: a shared log (worker -> UI) and the machine status the worker last saw
    """
    CREATE TABLE log (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        at REAL NOT NULL,
        level TEXT NOT NULL,
        source TEXT NOT NULL,
        job_id INTEGER,
        message TEXT NOT NULL
    );
    CREATE TABLE machine_status (
        id INTEGER PRIMARY KEY CHECK (id = 1),
        at REAL NOT NULL,
        status TEXT NOT NULL
    );
    """,
]

SCHEMA_VERSION = len(MIGRATIONS)


def migrate(conn: sqlite3.Connection, path: str, target: int = SCHEMA_VERSION) -> int:
    """Bring ``conn`` to version ``target``; returns the version found before."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        found = conn.execute("PRAGMA user_version").fetchone()[0]
        if found > SCHEMA_VERSION:
            raise QueueSchemaError(f"{path}: queue database has schema version {found}, this "
                                   f"knit-station knows up to {SCHEMA_VERSION}; upgrade "
                                   "knit-station or use another data root")
        if found == 0:
            tables = conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
            if tables:
                raise QueueSchemaError(f"{path}: is an SQLite database but not a knit-station "
                                       f"queue (tables {', '.join(t[0] for t in tables)}); "
                                       "point data_root elsewhere")
        for version in range(found, target):
            for statement in MIGRATIONS[version].split(";"):
                if statement.strip():
                    conn.execute(statement)
            conn.execute(f"PRAGMA user_version = {version + 1}")
        conn.execute("COMMIT")
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    return found
