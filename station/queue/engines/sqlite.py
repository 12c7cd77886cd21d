"""The embedded engine: one SQLite file (WAL, busy timeout, ``BEGIN IMMEDIATE`` writes).

Its change counter is SQLite's own ``PRAGMA data_version``: it moves whenever another
connection commits, costs no table read, and a watch keeps a connection of its own for it, so
a change made by the same process through its queue connection is seen too.
"""

from __future__ import annotations

import os
import sqlite3
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from planner.errors import InputError
from station.jobs.private import FILE_MODE
from station.queue.schema import migrate
from station.queue.url import QueueURL


def _connect(path: Path) -> sqlite3.Connection:
    conn = sqlite3.connect(path, timeout=30.0, isolation_level=None, check_same_thread=False)
    conn.execute("PRAGMA busy_timeout = 30000")
    return conn


class SqliteEngine:
    kind = "sqlite"
    for_update = ""  # BEGIN IMMEDIATE already holds the whole file
    skip_locked = ""

    def __init__(self, url: QueueURL):
        self.path = Path(url.target)
        self.shown = url.shown
        self._lock = threading.RLock()
        try:
            self._conn = _connect(self.path)
            self._conn.execute("PRAGMA journal_mode = WAL")
            self._conn.execute("PRAGMA synchronous = FULL")
            self._conn.execute("PRAGMA foreign_keys = ON")
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a usable queue database ({exc}); move it away "
                             "or point data_root elsewhere") from None
        migrate(self._conn, str(self.path))
        # the queue names every job's files: private like the folders (SQLite gives its -wal
        # and -shm files the database file's mode); another user's queue is theirs to protect
        st = os.stat(self.path)
        if st.st_uid == os.geteuid() and st.st_mode & 0o777 != FILE_MODE:
            os.chmod(self.path, FILE_MODE)

    @contextmanager
    def write(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                yield self._conn
            except BaseException:
                self._conn.execute("ROLLBACK")
                raise
            self._conn.execute("COMMIT")

    @contextmanager
    def reading(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            yield self._conn

    def announce(self, tx: sqlite3.Connection, topic: str) -> None:
        """Nothing to send: every commit moves ``data_version`` for the other connections."""

    def watch(self) -> SqliteWatch:
        return SqliteWatch(self.path)

    def reset_ids(self, tx: sqlite3.Connection, table: str) -> None:
        """AUTOINCREMENT already continues after the largest id ever inserted."""

    def close(self) -> None:
        with self._lock:
            self._conn.close()


class SqliteWatch:
    """Waits on ``PRAGMA data_version`` of a connection of its own (checked every
    ``interval`` s: a read of one counter in shared memory, not of the queue)."""

    def __init__(self, path: Path, interval: float = 0.05):
        self._conn = _connect(path)
        self._interval = interval
        self._seen = self._version()

    def _version(self) -> int:
        return self._conn.execute("PRAGMA data_version").fetchone()[0]

    def wait(self, timeout: float) -> bool:
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            now = self._version()
            if now != self._seen:
                self._seen = now
                return True
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            time.sleep(min(self._interval, left))

    def close(self) -> None:
        self._conn.close()
