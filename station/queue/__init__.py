"""The persistent job queue (SQLite). Every write to the queue goes through ``store.JobQueue``.

``schema`` holds the versioned tables and their migrations; ``store`` the one class that reads
and writes them. Several processes (the TUI, a worker, ``knit-station queue``) may open the same
database at once: WAL mode, a busy timeout and ``BEGIN IMMEDIATE`` transactions with
compare-and-set state changes keep them from losing or doubling a job.
"""

from station.queue.schema import SCHEMA_VERSION, QueueSchemaError
from station.queue.store import JobNotFound, JobQueue, LogEntry

__all__ = ["SCHEMA_VERSION", "JobNotFound", "JobQueue", "LogEntry", "QueueSchemaError"]
