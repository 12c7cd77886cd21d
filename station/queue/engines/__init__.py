"""The two stores behind ``JobQueue``: the embedded SQLite file and a shared PostgreSQL server.

``open_engine(url)`` picks one from a parsed queue URL. Both speak the same SQL (``?``
placeholders, the schema of ``station.queue.schema``); ``base.Engine`` is what ``JobQueue``
may ask of them.
"""

from __future__ import annotations

from station.queue.engines.base import ChangeWatch, Engine
from station.queue.url import QueueURL


def open_engine(url: QueueURL) -> Engine:
    """Connect to (and migrate) the queue at ``url``."""
    if url.engine == "sqlite":
        from station.queue.engines.sqlite import SqliteEngine

        return SqliteEngine(url)
    from station.queue.engines.postgres import PostgresEngine

    return PostgresEngine(url)


__all__ = ["ChangeWatch", "Engine", "open_engine"]
