"""The persistent job queue. Every write to the queue goes through ``store.JobQueue``.

``schema`` holds the versioned tables and their migrations; ``store`` the one class that reads
and writes them; ``engines`` the two stores behind it (SQLite, the embedded default, and
PostgreSQL for a shop of stations), chosen by ``url``; ``stations`` and ``claim`` the shop's
stations, leases and pins; ``transfer`` the JSON-lines export and import. Several processes
(the TUI, workers, ``knit-station queue``) may open the same database at once: one
transaction per change (SQLite ``BEGIN IMMEDIATE``, PostgreSQL row locks) with
compare-and-set state changes keeps them from losing or doubling a job.
"""

from station.queue.schema import SCHEMA_VERSION, QueueSchemaError
from station.queue.stations import StationInfo, StationRow
from station.queue.store import JobNotFound, JobQueue, LogEntry


def open_queue(cfg) -> JobQueue:
    """The queue a ``StationConfig`` names (its ``queue`` URL, its ``data_root``)."""
    return JobQueue(cfg.data_root, url=cfg.queue or None)


__all__ = ["SCHEMA_VERSION", "JobNotFound", "JobQueue", "LogEntry", "QueueSchemaError",
           "StationInfo", "StationRow", "open_queue"]
