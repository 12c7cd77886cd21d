"""What ``JobQueue`` asks of a store: transactions, reads, row locks, change announcements.

SQL is written once with ``?`` placeholders; an engine translates what its driver needs. A
write is one transaction (``write()``): on SQLite ``BEGIN IMMEDIATE`` (the whole file is
locked, so a read inside it is already exclusive), on PostgreSQL a transaction whose reads of
rows it will change take row locks (``for_update``) and whose claim skips rows another station
holds (``skip_locked``). ``announce`` inside a write tells every ``ChangeWatch`` once the
transaction commits.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Any, Protocol


class Tx(Protocol):
    """A connection inside (or, for reads, outside) a transaction."""

    def execute(self, sql: str, args: Sequence[Any] = ()) -> Any:
        """Run ``sql``; the result has ``fetchone()`` and ``fetchall()``."""


class ChangeWatch(Protocol):
    """Wakes a waiter when the queue changes (any job, setting, log line or station)."""

    def wait(self, timeout: float) -> bool:
        """Block until the queue changed since the last call (True) or ``timeout`` passed
        (False). Returns at once if a change came in between two calls."""

    def close(self) -> None: ...


class Engine(Protocol):
    kind: str  # "sqlite" | "postgresql"
    shown: str  # the queue URL for messages (no password)
    for_update: str  # appended to a SELECT of rows a write will change
    skip_locked: str  # appended to the claim's SELECT: rows another station locks are skipped

    def write(self) -> AbstractContextManager[Tx]: ...

    def reading(self) -> AbstractContextManager[Tx]: ...

    def announce(self, tx: Tx, topic: str) -> None: ...

    def watch(self) -> ChangeWatch: ...

    def reset_ids(self, tx: Tx, table: str) -> None:
        """After rows were inserted with explicit ids: the next automatic id follows them."""

    def close(self) -> None: ...


def rows(tx: Tx, sql: str, args: Sequence[Any] = ()) -> list[tuple]:
    return list(tx.execute(sql, tuple(args)).fetchall())

