"""End to end: real ``knit-station worker --station`` processes (each with its bundled
simulator) sharing one throw-away PostgreSQL queue and one data root; a kill -9 of one station
while it knits, the survivor expiring its lease, the operator's retry, the shop view and
``queue list --json`` from the CLI; and the station-name, bad-URL, unreachable-server and
changed-file refusals as the operator meets them."""

from __future__ import annotations

import json
import os
import signal
import socket
import time
from pathlib import Path

import pytest
from worker_proc import add_planned_tubes, start_worker

from station.cli import main
from station.jobs import JobState
from station.queue import JobQueue

S = JobState
pytestmark = pytest.mark.integration


def planned_jobs(root: Path, url: str | None, tmp_path: Path, n: int,
                 courses: int = 30) -> list[int]:
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with JobQueue(root, url=url) as q:
        return add_planned_tubes(q, mesh, n, courses)


def config(tmp_path: Path, root: Path, url: str, lease: float = 3.0, speed: float = 40) -> Path:
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'data_root = "{root}"\nqueue = "{url}"\n[machine]\nsim_speed = {speed}\n'
                   f"[worker]\npoll_seconds = 0.05\nlease = {lease}\n")
    return cfg


def wait_for(what, check, limit: float = 60.0, procs=()):
    deadline = time.monotonic() + limit
    while not (got := check()):
        for p in procs:
            if p.poll() is not None:
                raise AssertionError(f"a worker exited early ({p.returncode}): "
                                     f"{p.stderr.read()}")
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)
    return got


def test_two_stations_share_the_queue_and_a_killed_one_is_reclaimed(tmp_path, pg_url, capsys):
    root = tmp_path / "shared"
    ids = planned_jobs(root, pg_url, tmp_path, 5)
    cfg = config(tmp_path, root, pg_url)
    a = start_worker(cfg, "sim", "--station", "a")
    b = start_worker(cfg, "sim", "--station", "b")
    try:
        with JobQueue(root, url=pg_url) as q:
            victim = wait_for("station b knitting", lambda: next(
                (j for j in q.jobs((S.KNITTING,)) if j.station == "b" and j.last_course >= 2),
                None), procs=(a, b))
            os.killpg(b.pid, signal.SIGKILL)
            b.wait(10)
            t_kill = time.monotonic()
            wait_for("the lease to expire", lambda: q.get(victim.id).state is S.INTERRUPTED,
                     limit=20, procs=(a,))
            reclaimed_after = time.monotonic() - t_kill
            assert "station b silent" in q.get(victim.id).reason
            assert reclaimed_after < 3.0 + 2.0  # lease 3 s, a heartbeat every lease/3
            assert main(["queue", "--config", str(cfg), "retry", str(victim.id),
                         "--from-course", str(q.get(victim.id).last_course)]) == 0
            wait_for("every job done", lambda: all(q.get(i).state is S.DONE for i in ids),
                     limit=90, procs=(a,))
            for i in ids:
                assert [h.new for h in q.history(i)].count(S.DONE) == 1  # knitted once
            assert q.get(victim.id).station == "a"
            assert {h.station for h in q.history(victim.id) if h.new is S.KNITTING} == {"a", "b"}
        capsys.readouterr()
        assert main(["shop", "--config", str(cfg), "--json"]) == 0
        shop = {s["name"]: s for s in json.loads(capsys.readouterr().out)["stations"]}
        assert shop["b"]["state"] == "lost" and not shop["b"]["live"]
        assert shop["a"]["live"] and shop["a"]["machine"] == "sim"
        assert shop["a"]["done_today"] + shop["b"]["done_today"] == len(ids)
        assert main(["queue", "--config", str(cfg), "list", "--json"]) == 0
        listed = json.loads(capsys.readouterr().out)["jobs"]
        assert {j["station"] for j in listed} <= {"a", "b"} and all(j["station"] for j in listed)
    finally:
        for p in (a, b):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(20)
    assert a.returncode == 130, a.stderr.read()  # stopped by our SIGTERM, cleanly


def test_a_live_station_name_is_refused_with_nothing_claimed(tmp_path, pg_url):
    root = tmp_path / "shared"
    ids = planned_jobs(root, pg_url, tmp_path, 1)
    cfg = config(tmp_path, root, pg_url, speed=2)
    first = start_worker(cfg, "sim", "--station", "same")
    try:
        with JobQueue(root, url=pg_url) as q:
            wait_for("the first worker knitting", lambda: q.get(ids[0]).state is S.KNITTING,
                     procs=(first,))
            second = start_worker(cfg, "sim", "--station", "same")
            err = second.communicate(timeout=60)[1]
            assert second.returncode == 3
            [line] = err.strip().splitlines()
            assert "station 'same' is live on" in line and "another --station NAME" in line
            assert q.get(ids[0]).station == "same" and q.get(ids[0]).state is S.KNITTING
    finally:
        os.killpg(first.pid, signal.SIGTERM)
        first.wait(20)


def test_bad_url_and_unreachable_server_exit_3_and_4(tmp_path, capsys):
    assert main(["queue", "--data-root", str(tmp_path / "d"), "--queue", "pg://x/y",
                 "list"]) == 3
    assert "unknown scheme 'pg'" in capsys.readouterr().err
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    pytest.importorskip("psycopg", reason="psycopg is in the test extra")
    assert main(["shop", "--data-root", str(tmp_path / "d"), "--queue",
                 f"postgresql://knit@127.0.0.1:{port}/shop"]) == 4
    [line] = capsys.readouterr().err.strip().splitlines()
    assert "cannot connect" in line and f"127.0.0.1:{port}/shop" in line
    bad = tmp_path / "c.toml"
    bad.write_text('queue = "postgresql://knit@host:notaport/db"\n')
    assert main(["worker", "--config", str(bad), "--once"]) == 3
    assert "c.toml: queue URL" in capsys.readouterr().err


def test_a_changed_program_is_refused_by_the_station(tmp_path, queue_url, capsys):
    root = tmp_path / "data"
    [job_id] = planned_jobs(root, queue_url, tmp_path, 1)
    with JobQueue(root, url=queue_url) as q:
        (q.folder(q.get(job_id)) / "program.dat").write_bytes(b"swapped")
    cfg = config(tmp_path, root, queue_url or f"sqlite://{root}/queue.sqlite3", speed=0)
    assert main(["worker", "--config", str(cfg), "--once", "--unattended"]) == 1
    with JobQueue(root, url=queue_url) as q:
        job = q.get(job_id)
        assert job.state is S.FAILED and "program.dat changed since the queue recorded it" in \
            job.reason


@pytest.mark.slow
def test_a_station_back_after_its_lease_asks_its_machine(tmp_path, pg_url):
    """b knits on an external knit-sim and is killed; a (live) expires b's lease, so the job
    is interrupted; the machine finishes it meanwhile; b comes back under its name, takes the
    job back, asks the machine and records it done — knitted once (the simulator's journal)."""
    from simproc import launch, stop
    from worker_proc import journal

    root = tmp_path / "shared"
    [job_id] = planned_jobs(root, pg_url, tmp_path, 1, courses=30)  # 62 courses at 20/s
    cfg = config(tmp_path, root, pg_url, lease=3.0)
    log = tmp_path / "journal.jsonl"
    sim, url = launch("--tcp", "127.0.0.1:0", "--speed", "20", "--journal", str(log))
    b = start_worker(cfg, url, "--station", "b")
    a = None
    try:
        with JobQueue(root, url=pg_url) as q:
            wait_for("b knitting", lambda: q.get(job_id).state is S.KNITTING and
                     q.get(job_id).last_course >= 2, procs=(b,))
            assert q.get(job_id).station == "b"
            a = start_worker(cfg, "sim", "--station", "a")  # the live station of the shop
            os.killpg(b.pid, signal.SIGKILL)
            b.wait(10)
            wait_for("a to expire b's lease", lambda: q.get(job_id).state is S.INTERRUPTED,
                     limit=20, procs=(a,))
            wait_for("the machine to finish", lambda: [r["event"] for r in journal(log)] ==
                     ["start", "finished"], limit=30)
            back = start_worker(cfg, url, "--station", "b", "--once")
            assert back.wait(60) == 0, back.stderr.read()
            job = q.get(job_id)
            assert job.state is S.DONE and job.station == "b"
            reasons = [h.reason for h in q.history(job_id)]
            assert any(r.startswith("station b silent for") for r in reasons)
            assert any("is back: asking its machine" in r for r in reasons)
            assert "the machine finished job00001.dat (62 courses)" in job.reason
        assert [r["event"] for r in journal(log)] == ["start", "finished"]  # knitted once
    finally:
        for p in (a, b):
            if p is not None and p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(20)
        assert stop(sim) == 0


def test_cli_pins_and_moves_a_queue_from_sqlite_to_postgres(tmp_path, pg_url, capsys):
    """The operator's path: ``queue add --station/--pin-profile`` on the SQLite queue,
    ``queue export --out``, ``queue import`` into PostgreSQL (same data root), the listing the
    same on both; importing again is refused whole."""
    root = tmp_path / "data"
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    base = ["queue", "--data-root", str(root)]
    assert main([*base, "add", str(mesh), "--name", "pinned", "--station", "s7"]) == 0
    assert main([*base, "add", str(mesh), "--name", "fits", "--pin-profile", "--copies",
                 "2"]) == 0
    assert main([*base, "pause", "--reason", "moving to the shop queue"]) == 0
    capsys.readouterr()
    assert main([*base, "list", "--json"]) == 0
    before = json.loads(capsys.readouterr().out)
    assert [j["pins"] for j in before["jobs"]] == [
        {"station": "s7"}, {"gauge": 15, "needles": 540, "carriers": 10}]
    out = tmp_path / "queue.jsonl"
    assert main([*base, "export", "--out", str(out)]) == 0
    assert main([*base, "--queue", pg_url, "import", str(out)]) == 0
    said = capsys.readouterr().out
    assert "imported 2 job(s), 2 state change(s)" in said and "warning" not in said
    assert main([*base, "--queue", pg_url, "list", "--json"]) == 0
    after = json.loads(capsys.readouterr().out)
    assert after == before
    assert main([*base, "--queue", pg_url, "import", str(out)]) == 3
    assert "is already in" in capsys.readouterr().err
    assert main([*base, "--queue", pg_url, "list", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["jobs"]) == 2


def test_a_changed_mesh_is_refused_before_planning(tmp_path, queue_url):
    root = tmp_path / "data"
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with JobQueue(root, url=queue_url) as q:
        job = q.add(mesh, name="edited")
        (q.folder(job) / job.mesh).write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n")
    cfg = config(tmp_path, root, queue_url or f"sqlite://{root}/queue.sqlite3", speed=0)
    assert main(["worker", "--config", str(cfg), "--once", "--unattended"]) == 1
    with JobQueue(root, url=queue_url) as q:
        job = q.get(job.id)
        assert job.state is JobState.FAILED and "mesh.obj changed since the queue recorded " \
            "it" in job.reason
        assert not (q.folder(job) / "program.dat").exists()  # nothing was planned
