"""A shop's queue on both engines (``queue_url``: SQLite and a throw-away PostgreSQL):
claims in one transaction, pins, station registration, heartbeats and lease expiry, the
change watch, file hashes, and export/import between the engines."""

from __future__ import annotations

import json
import threading
import time

import pytest

from planner.errors import InputError
from station.jobs import JobState
from station.queue import JobQueue, StationInfo
from station.queue.errors import JobFileChanged, QueueUnreachable, StationLiveError
from station.queue.hashes import check_files

S = JobState


class Clock:
    def __init__(self, t: float = 1_000_000.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


def station(name: str, **kw) -> StationInfo:
    base = dict(name=name, host="host-" + name, pid=1, machine="sim", gauge=15, needles=540,
                carriers=10, lease=30.0)
    return StationInfo(**(base | kw))


@pytest.fixture
def clock():
    return Clock()


@pytest.fixture
def q(tmp_path, queue_url, clock):
    with JobQueue(tmp_path / "data", url=queue_url, clock=clock) as queue:
        yield queue


def test_claim_takes_the_first_fitting_job_and_names_the_station(q, mesh):
    a, b = q.add(mesh, name="a"), q.add(mesh, name="b")
    got = q.claim(station("s1"))
    assert (got.id, got.state, got.station) == (a.id, S.PLANNING, "s1")
    h = q.history(a.id)[-1]
    assert (h.old, h.new) == (S.QUEUED, S.PLANNING) and "claimed by station s1" in h.reason
    q.transition(a.id, S.PLANNED, "planned")
    # planned jobs come first in queue order: a (planned) before b (queued)
    got = q.claim(station("s2"))
    assert (got.id, got.state, got.station) == (a.id, S.TRANSFERRING, "s2")
    assert q.claim(station("s2"), states=(S.PLANNED,)) is None
    assert q.claim(station("s3")).id == b.id
    assert q.claim(station("s3")) is None


def test_pins_to_a_station_and_to_a_profile(q, mesh):
    only_s2 = q.add(mesh, name="only-s2", pins={"station": "s2"})
    fine_gauge = q.add(mesh, name="g18", pins={"gauge": 18, "needles": 600, "carriers": 8})
    free = q.add(mesh, name="free")
    assert q.get(only_s2.id).pins == {"station": "s2"}
    s1 = station("s1")
    assert q.next_runnable(s1).id == free.id
    assert q.claim(s1).id == free.id and q.claim(s1) is None
    assert q.claim(station("s18", gauge=18, needles=540)) is None  # too few needles
    assert q.claim(station("s18", gauge=18, needles=800, carriers=8)).id == fine_gauge.id
    assert q.claim(station("s2")).id == only_s2.id


def test_bad_pins_are_refused_before_anything_is_queued(q, mesh):
    with pytest.raises(InputError, match="unknown key"):
        q.add(mesh, pins={"colour": "red"})
    with pytest.raises(InputError, match="gauge = 0 must be a whole number 1..100"):
        q.add(mesh, pins={"gauge": 0})
    with pytest.raises(InputError, match="station name '../x' is refused"):
        q.add(mesh, pins={"station": "../x"})
    assert q.jobs() == []


def test_racing_claims_never_share_a_job(tmp_path, q, mesh):
    ids = [q.add(mesh, name=f"j{i}").id for i in range(40)]
    won: dict[str, list[int]] = {}

    def run(name: str) -> None:
        with JobQueue(tmp_path / "data", url=q.url.target if q.engine != "sqlite" else None
                      ) as mine:
            got = won.setdefault(name, [])
            while (job := mine.claim(station(name))) is not None:
                got.append(job.id)

    threads = [threading.Thread(target=run, args=(f"s{i}",)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    claimed = [j for got in won.values() for j in got]
    assert sorted(claimed) == ids
    assert {j.station for j in q.jobs()} <= set(won) and all(
        q.get(j).station == name for name, got in won.items() for j in got)


def test_a_live_station_name_is_refused_and_freed_by_release_or_silence(q, clock):
    token = q.register_station(station("s1"))
    with pytest.raises(StationLiveError, match="station 's1' is live on host-s1"):
        q.register_station(station("s1", host="elsewhere"))
    q.release_station("s1", token)
    token = q.register_station(station("s1", host="elsewhere"))
    assert q.heartbeat("s1", token, state="idle")
    clock.t += 31
    assert q.register_station(station("s1", host="third")) != token  # silent past its lease
    assert not q.heartbeat("s1", token, state="idle")  # the old run lost the name


def test_a_silent_station_loses_its_jobs_to_interrupted(q, mesh, clock):
    tok1 = q.register_station(station("s1"))
    tok2 = q.register_station(station("s2", lease=100.0))
    job = q.add(mesh, name="held")
    assert q.claim(station("s1")).id == job.id
    q.transition(job.id, S.PLANNED, "planned")
    assert q.claim(station("s1")).state is S.TRANSFERRING
    q.transition(job.id, S.READY, "sent")
    q.transition(job.id, S.KNITTING, "knitting", last_course=7)
    other = q.add(mesh, name="other")
    assert q.claim(station("s2")).id == other.id
    clock.t += 20
    assert q.heartbeat("s2", tok2, state="planning", job_id=other.id)
    assert q.expire_stations() == []  # s1 is 20 s silent, lease 30 s
    clock.t += 15
    lost = q.expire_stations()
    assert [j.id for j in lost] == [job.id]
    assert q.get(job.id).state is S.INTERRUPTED
    assert "station s1 silent for 35 s (lease 30 s)" in q.get(job.id).reason
    assert "at course 7" in q.get(job.id).reason
    assert q.get(other.id).state is S.PLANNING  # s2 is alive
    assert not q.heartbeat("s1", tok1, state="knitting")  # s1 comes back: it must stop
    rows = {r.name: r for r in q.stations()}
    assert rows["s1"].state == "lost" and not rows["s1"].live
    assert rows["s2"].live and rows["s2"].job_id == other.id and rows["s2"].job_name == "other"


def test_jobs_done_today_are_counted_per_station(q, mesh, clock):
    q.register_station(station("s1"))
    for name in ("a", "b"):
        job = q.add(mesh, name=name)
        job = q.claim(station("s1"))
        q.transition(job.id, S.PLANNED, "planned")
        job = q.claim(station("s1"))
        for s in (S.READY, S.KNITTING, S.DONE):
            q.transition(job.id, s, s.value)
    [row] = q.stations()
    assert row.done_today == 2 and q.history(job.id)[-1].station == "s1"


def test_watch_wakes_on_a_change_from_another_connection(tmp_path, q, mesh):
    watch = q.watch()
    try:
        assert not watch.wait(0.2)  # nothing changed
        other = JobQueue(tmp_path / "data", url=None if q.engine == "sqlite" else q.url.target)
        timer = threading.Timer(0.3, lambda: other.add(mesh, name="late"))
        t0 = time.monotonic()
        timer.start()
        assert watch.wait(10.0)
        waited = time.monotonic() - t0
        timer.join()
        other.close()
        assert 0.25 <= waited < 5.0  # woken by the change, not by the timeout
        assert not watch.wait(0.1)  # that change was reported once
        q.pause("by the test")
        assert watch.wait(5.0)
    finally:
        watch.close()


def test_hashes_are_recorded_and_a_changed_file_is_refused(q, mesh):
    job = q.add(mesh, name="h")
    assert set(job.hashes) == {job.mesh}
    folder = q.folder(job)
    check_files(job.id, folder, job.hashes, [job.mesh])
    (folder / job.mesh).write_text("v 0 0 0\n")
    with pytest.raises(JobFileChanged, match=f"job {job.id}: .*mesh.obj changed since the "
                                             "queue recorded it"):
        check_files(job.id, folder, job.hashes, [job.mesh])


def test_export_then_import_into_the_other_engine_loses_nothing(tmp_path, q, mesh, pg_url):
    a = q.add(mesh, name="a", copies=2, pins={"station": "s1"})
    q.add(mesh, name="b", priority=3)
    job = q.claim(station("s1"))
    q.transition(job.id, S.PLANNED, "planned", artefacts={"dat": "program.dat"},
                 stats={"stitches": 12.0}, total_courses=40)
    q.cancel(a.id if job.id != a.id else q.jobs()[-1].id)
    q.pause("moving the queue")
    lines = list(q.export_jsonl())
    target_url = None if q.engine != "sqlite" else pg_url
    with JobQueue(tmp_path / "data", url=target_url) as target:
        report = target.import_jsonl(lines, "export.jsonl")
        assert report.jobs == 2 and report.missing_folders == []
        assert target.jobs() == q.jobs()
        for j in q.jobs():
            assert target.history(j.id) == q.history(j.id)
        assert [(e.level, e.message) for e in target.logs()] == [
            (e.level, e.message) for e in q.logs()]
        assert target.paused and target.pause_reason == "moving the queue"
        assert target.add(mesh, name="c").id == max(j.id for j in q.jobs()) + 1
        # the same file again: refused whole, nothing doubled
        with pytest.raises(InputError, match="export.jsonl:2: job 1 .* is already in"):
            target.import_jsonl(lines, "export.jsonl")
        assert len(target.jobs()) == 3


def test_a_bad_export_line_imports_nothing(q, mesh):
    header = json.dumps({"kind": "knit-station-queue", "schema": 3})
    good = dict(kind="job", id=7, name="x", folder="00007-x", mesh="mesh.obj",
                params={"start": [0], "end": [1]}, state="queued", position=1, created=0.0,
                updated=0.0, history=[])
    cases = {"not JSON": [header, json.dumps(good), "{oops"],
             "unknown state 'melted'": [header, json.dumps(good | {"state": "melted"})],
             "unknown jobs column": [header, json.dumps(good | {"colour": 1})],
             "not a knit-station queue export": [json.dumps(good)],
             "schema version 99": [json.dumps({"kind": "knit-station-queue", "schema": 99})]}
    for words, lines in cases.items():
        with pytest.raises(InputError, match=words):
            q.import_jsonl(lines, "f.jsonl")
        assert q.jobs() == []


def test_bad_urls_and_an_unreachable_server_are_one_line_errors(tmp_path):
    for url, words in [("mysql://u@h/db", "unknown scheme 'mysql'"),
                       ("postgresql://u@h:99999/db", "port is not a number"),
                       ("postgresql://u:secret@h:5432/", "needs a host and a database"),
                       ("sqlite://relative.db", "needs a file path")]:
        with pytest.raises(InputError, match=words) as err:
            JobQueue(tmp_path / "d", url=url)
        assert "secret" not in str(err.value) and "\n" not in str(err.value)
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    pytest.importorskip("psycopg", reason="psycopg is in the test extra")
    with pytest.raises(QueueUnreachable, match=f"127.0.0.1:{port}/shop: cannot connect") as err:
        JobQueue(tmp_path / "d", url=f"postgresql://knit:pw@127.0.0.1:{port}/shop")
    assert err.value.exit_code == 4 and "pw" not in str(err.value)


def test_a_dropped_server_connection_is_one_error_then_reconnects(tmp_path, pg_url, mesh):
    import psycopg

    with JobQueue(tmp_path / "data", url=pg_url) as q:
        job = q.add(mesh, name="a")
        with psycopg.connect(pg_url, autocommit=True) as admin:
            admin.execute("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE "
                          "datname = current_database() AND pid <> pg_backend_pid()")
        with pytest.raises(QueueUnreachable, match="connection lost") as err:
            q.cancel(job.id)
        assert err.value.exit_code == 4
        assert q.get(job.id).state is S.QUEUED  # the failed step changed nothing
        assert q.cancel(job.id).state is S.CANCELLED  # the next step reconnects
