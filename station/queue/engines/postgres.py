"""The shop engine: one PostgreSQL database shared by every station (``psycopg`` 3).

Writes are transactions on an autocommit connection (``conn.transaction()``); a read of a row
the transaction will change locks it (``SELECT … FOR UPDATE``), and the claim skips rows
another station is claiming (``FOR UPDATE SKIP LOCKED``), so stations never wait on each
other's claims and never both win one. Every write ``announce``s itself with ``pg_notify`` on
the channel ``knit_queue``; PostgreSQL delivers it at commit to every ``LISTEN``ing watch (the
UI, idle workers), so nobody re-reads the queue on a timer.

The applied schema version is the one row of ``knit_schema``; migrations run under an advisory
lock, so stations started at once migrate once. A server that cannot be reached is
``QueueUnreachable`` (exit 4) naming the URL without its password.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from station.queue.errors import QueueUnreachable
from station.queue.schema import SCHEMA_VERSION, QueueSchemaError, run_migrations
from station.queue.url import QueueURL

CHANNEL = "knit_queue"
_MIGRATION_LOCK = 7_215_001  # pg_advisory_xact_lock key: one migrating station at a time
_CONNECT_TIMEOUT = 5  # seconds: a station must not hang at start-up on a dead server


def _psycopg():
    try:
        import psycopg
    except ImportError:
        from planner.errors import InputError

        raise InputError("a postgresql:// queue needs psycopg: pip install 'knit-station[shop]'"
                         ) from None
    return psycopg


def _first_line(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def migrate(conn, shown: str, target: int = SCHEMA_VERSION) -> int:
    """Bring the database of ``conn`` (autocommit) to version ``target``; returns the version
    found before. Refuses a newer schema and a database that holds other tables."""
    with conn.transaction():
        conn.execute("SELECT pg_advisory_xact_lock(%s)", (_MIGRATION_LOCK,))
        if conn.execute("SELECT to_regclass('knit_schema')").fetchone()[0] is None:
            tables = [r[0] for r in conn.execute(
                "SELECT tablename FROM pg_tables WHERE schemaname = current_schema()")]
            if tables:
                raise QueueSchemaError(
                    f"queue {shown}: the database is not a knit-station queue (tables "
                    f"{', '.join(sorted(tables)[:8])}); give an empty database")
            conn.execute("CREATE TABLE knit_schema (version BIGINT NOT NULL)")
            conn.execute("INSERT INTO knit_schema VALUES (0)")
        found = conn.execute("SELECT version FROM knit_schema").fetchone()[0]
        run_migrations(conn.execute, found, target, "postgresql",
                       lambda v: conn.execute("UPDATE knit_schema SET version = %s", (v,)),
                       f"queue {shown}")
    return found


class _Tx:
    """``?`` placeholders (the SQL both engines share) turned into psycopg's ``%s``."""

    def __init__(self, conn):
        self._conn = conn

    def execute(self, sql: str, args: Sequence[Any] = ()) -> Any:
        return self._conn.execute(sql.replace("?", "%s"), tuple(args))


class PostgresEngine:
    kind = "postgresql"
    for_update = " FOR UPDATE"
    skip_locked = " FOR UPDATE SKIP LOCKED"

    def __init__(self, url: QueueURL):
        self._psycopg = _psycopg()
        self._url = url.target
        self.shown = url.shown
        self._lock = threading.RLock()
        self._conn = self._connect()
        migrate(self._conn, self.shown)

    def _connect(self):
        try:
            return self._psycopg.connect(self._url, autocommit=True,
                                         connect_timeout=_CONNECT_TIMEOUT)
        except self._psycopg.Error as exc:
            raise QueueUnreachable(f"queue {self.shown}: cannot connect: {_first_line(exc)}; "
                                   "check that the server runs and the URL (config key queue "
                                   "or --queue)") from None

    def _lost(self, exc: Exception) -> QueueUnreachable:
        return QueueUnreachable(f"queue {self.shown}: connection lost: {_first_line(exc)}; "
                                "nothing was changed by the failed step")

    def _ensure(self):
        if self._conn.closed or self._conn.broken:
            self._conn = self._connect()
        return self._conn

    @contextmanager
    def write(self) -> Iterator[_Tx]:
        with self._lock:
            try:
                conn = self._ensure()
                with conn.transaction():
                    yield _Tx(conn)
            except self._psycopg.OperationalError as exc:
                raise self._lost(exc) from None

    @contextmanager
    def reading(self) -> Iterator[_Tx]:
        with self._lock:
            try:
                yield _Tx(self._ensure())
            except self._psycopg.OperationalError as exc:
                raise self._lost(exc) from None

    def announce(self, tx: _Tx, topic: str) -> None:
        tx.execute("SELECT pg_notify(?, ?)", (CHANNEL, topic))

    def watch(self) -> PostgresWatch:
        return PostgresWatch(self)

    def reset_ids(self, tx: _Tx, table: str) -> None:
        tx.execute(f"SELECT setval(pg_get_serial_sequence('{table}', 'id'), "
                   f"GREATEST((SELECT MAX(id) FROM {table}), 1))")

    def close(self) -> None:
        with self._lock:
            self._conn.close()


class PostgresWatch:
    """A ``LISTEN knit_queue`` connection of its own; ``wait`` returns on the first
    notification (pushed by the server at the writer's commit)."""

    def __init__(self, engine: PostgresEngine):
        self._engine = engine
        self._conn = engine._connect()
        self._conn.execute(f"LISTEN {CHANNEL}")

    def wait(self, timeout: float) -> bool:
        try:
            got = False
            for _ in self._conn.notifies(timeout=max(0.0, timeout), stop_after=1):
                got = True
            if got:  # several commits in a burst wake the waiter once
                for _ in self._conn.notifies(timeout=0.0):
                    pass
            return got
        except self._engine._psycopg.OperationalError as exc:
            raise self._engine._lost(exc) from None

    def close(self) -> None:
        self._conn.close()
