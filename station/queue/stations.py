"""Stations: the named workers of a shop, their heartbeats and leases.

A worker registers its station (name, host, machine port, profile) and gets a token for this
run; it heartbeats with that token. A name whose last heartbeat is younger than its lease
belongs to a live worker and is refused to a second one. A station silent past its lease is
``lost``: any live station (``expire``) moves the jobs it held to ``interrupted``, so they are
seen and retried instead of waiting forever; the lost worker's next heartbeat fails and it
stops (when it comes back, start-up reconciliation asks its machine what became of the job).
Times are the stations' clocks (keep them in step, e.g. NTP); a lease of tens of seconds
tolerates ordinary drift.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass, field

from station.jobs import HELD_BY_WORKER
from station.queue.engines.base import Tx
from station.queue.errors import StationLiveError

#: Station states a worker reports; "stopped" and "lost" are set by the queue.
GONE = ("stopped", "lost")


@dataclass(frozen=True)
class StationInfo:
    """What a worker declares about itself when it registers."""

    name: str
    host: str
    pid: int
    machine: str  # the machine port URL ("sim" for the bundled simulator)
    gauge: int
    needles: int
    carriers: int
    lease: float = 30.0  # seconds of silence after which its jobs are interrupted


@dataclass(frozen=True)
class StationRow:
    """One station as the shop view shows it."""

    name: str
    host: str
    pid: int
    machine: str
    gauge: int
    needles: int
    carriers: int
    state: str  # idle | planning | knitting | … as reported; stopped | lost
    job_id: int | None
    job_name: str | None
    course: int | None
    started: float
    heartbeat: float
    lease: float
    live: bool  # heartbeat younger than the lease and not stopped/lost
    done_today: int
    status: dict = field(default_factory=dict)

    @property
    def shown_state(self) -> str:
        """What the shop view says: the reported state, stopped, lost, or silent (…)."""
        if self.state in GONE or self.live:
            return self.state
        return f"silent ({self.state})"


def _dead_here(host: str, pid: int, info: StationInfo) -> bool:
    """The holder ran on this host and its process is gone (killed; restarted at once)."""
    if host != info.host:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


def register(tx: Tx, info: StationInfo, now: float, for_update: str, force: bool = False) -> str:
    """Take the station name for this run; a token for its heartbeats. Refuses a live name
    (unless ``force``: the caller holds a lock that proves no other worker runs, or the holder
    was a process of this host that no longer exists)."""
    row = tx.execute(f"SELECT host, pid, state, heartbeat, lease FROM stations WHERE name = ?"
                     f"{for_update}", (info.name,)).fetchone()
    if row is not None:
        host, pid, state, beat, lease = row
        if not force and state not in GONE and now - beat < lease and \
                not _dead_here(host, pid, info):
            raise StationLiveError(
                f"station {info.name!r} is live on {host} (pid {pid}, heartbeat "
                f"{max(0.0, now - beat):.0f} s ago, lease {lease:g} s); give this worker "
                "another --station NAME or stop that one")
    token = uuid.uuid4().hex
    values = (token, info.host, info.pid, info.machine, info.gauge, info.needles,
              info.carriers, "starting", now, now, info.lease)
    if row is None:
        tx.execute("INSERT INTO stations (token, host, pid, machine, gauge, needles, carriers, "
                   "state, started, heartbeat, lease, name) "
                   "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", (*values, info.name))
    else:
        tx.execute("UPDATE stations SET token = ?, host = ?, pid = ?, machine = ?, gauge = ?, "
                   "needles = ?, carriers = ?, state = ?, started = ?, heartbeat = ?, "
                   "lease = ?, job_id = NULL, course = NULL, status = '{}' WHERE name = ?",
                   (*values, info.name))
    return token


def beat(tx: Tx, name: str, token: str, now: float, state: str, job_id: int | None,
         course: int | None, status: dict) -> bool:
    """Record a heartbeat; False if the station is no longer this run's (lost or taken)."""
    cur = tx.execute("UPDATE stations SET heartbeat = ?, state = ?, job_id = ?, course = ?, "
                     "status = ? WHERE name = ? AND token = ? AND state <> 'lost'",
                     (now, state, job_id, course, json.dumps(status), name, token))
    return cur.rowcount == 1


def release(tx: Tx, name: str, token: str, now: float) -> None:
    tx.execute("UPDATE stations SET state = 'stopped', heartbeat = ?, job_id = NULL, "
               "course = NULL WHERE name = ? AND token = ? AND state <> 'lost'",
               (now, name, token))


def silent(tx: Tx, now: float, skip_locked: str) -> list[tuple[str, float, float]]:
    """Stations past their lease, locked for this transaction: (name, heartbeat, lease)."""
    return [tuple(r) for r in tx.execute(
        f"SELECT name, heartbeat, lease FROM stations WHERE state NOT IN ('stopped', 'lost') "
        f"AND heartbeat + lease < ? ORDER BY name{skip_locked}", (now,)).fetchall()]


def mark_lost(tx: Tx, name: str) -> None:
    tx.execute("UPDATE stations SET state = 'lost' WHERE name = ?", (name,))


HELD_STATES = tuple(sorted(s.value for s in HELD_BY_WORKER))


def lost_reason(name: str) -> str:
    """How the reason of a job interrupted by ``name``'s lease expiry begins."""
    return f"station {name} silent for "


def day_start(now: float) -> float:
    """Local midnight before ``now`` (what "jobs done today" counts from)."""
    t = time.localtime(now)
    return time.mktime((t.tm_year, t.tm_mon, t.tm_mday, 0, 0, 0, 0, 0, -1))


def listing(tx: Tx, now: float) -> list[StationRow]:
    since = day_start(now)
    done = dict(tx.execute("SELECT station, COUNT(*) FROM state_changes WHERE new = 'done' "
                           "AND at >= ? AND station IS NOT NULL GROUP BY station",
                           (since,)).fetchall())
    out = []
    for r in tx.execute("SELECT s.name, s.host, s.pid, s.machine, s.gauge, s.needles, "
                        "s.carriers, s.state, s.job_id, j.name, s.course, s.started, "
                        "s.heartbeat, s.lease, s.status FROM stations s LEFT JOIN jobs j ON "
                        "j.id = s.job_id ORDER BY s.name").fetchall():
        (name, host, pid, machine, gauge, needles, carriers, state, job_id, job_name, course,
         started, heartbeat, lease, status) = r
        live = state not in GONE and now - heartbeat < lease
        out.append(StationRow(name, host, pid, machine, gauge, needles, carriers, state, job_id,
                              job_name, course, started, heartbeat, lease, live,
                              int(done.get(name, 0)), json.loads(status)))
    return out
