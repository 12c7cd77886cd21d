"""The job queue on both engines (SQLite and a throw-away PostgreSQL, the ``queue_url``
fixture): add, order, state changes with history, cancel/retry, pause, recovery of
interrupted jobs, schema migration, and two processes sharing one database."""

from __future__ import annotations

import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner.errors import InputError
from station.jobs import JobFolderError, JobState, JobStateError
from station.queue import SCHEMA_VERSION, JobQueue, QueueSchemaError
from station.queue.schema import migrate

ROOT = Path(__file__).resolve().parents[1]
S = JobState


@pytest.fixture
def q(tmp_path, queue_url):
    """An empty queue in a fresh data root, once per engine."""
    with JobQueue(tmp_path / "data", url=queue_url) as queue:
        yield queue


def test_add_copies_mesh_into_its_own_folder(q, mesh):
    job = q.add(mesh, name="sleeve", copies=2)
    assert job.state is S.QUEUED and job.copies == 2 and job.folder == f"{job.id:05d}-sleeve"
    folder = q.folder(job)
    assert folder.parent == q.data_root / "jobs"
    assert (folder / job.mesh).read_bytes() == mesh.read_bytes()
    [h] = q.history(job.id)
    assert h.old is None and h.new is S.QUEUED and str(mesh) in h.reason


def test_add_with_dotdot_name_is_refused_and_leaves_nothing(q, mesh):
    with pytest.raises(JobFolderError, match="refused"):
        q.add(mesh, name="../escape")
    assert q.jobs() == []
    assert list((q.data_root / "jobs").iterdir()) == []
    assert not (q.data_root / "escape").exists()


def test_add_missing_mesh_names_it(q, tmp_path):
    with pytest.raises(InputError, match="nope.obj: no such mesh"):
        q.add(tmp_path / "nope.obj")


def test_order_priority_then_position_and_move(q, mesh):
    a, b, c = (q.add(mesh, name=n) for n in "abc")
    assert [j.name for j in q.jobs()] == ["a", "b", "c"]
    q.move(c.id, -2)
    assert [j.name for j in q.jobs()] == ["c", "a", "b"]
    q.move(c.id, +1)
    assert [j.name for j in q.jobs()] == ["a", "c", "b"]
    q.set_priority(b.id, 5)
    assert [j.name for j in q.jobs()] == ["b", "a", "c"]
    assert q.next_runnable().id == b.id


def test_transitions_are_compare_and_set_and_recorded(q, mesh):
    job = q.add(mesh)
    q.transition(job.id, S.PLANNING, "worker took it", expect=S.QUEUED)
    with pytest.raises(JobStateError, match="is planning, expected queued"):
        q.transition(job.id, S.PLANNING, "second worker", expect=S.QUEUED)
    with pytest.raises(JobStateError, match="cannot go from planning to done"):
        q.transition(job.id, S.DONE, "skip")
    q.transition(job.id, S.PLANNED, "planned", artefacts={"dat": "program.dat"})
    assert q.get(job.id).artefacts == {"dat": "program.dat"}
    assert [(h.old, h.new) for h in q.history(job.id)] == [
        (None, S.QUEUED), (S.QUEUED, S.PLANNING), (S.PLANNING, S.PLANNED)]


def test_cancel_and_retry(q, mesh):
    job = q.add(mesh)
    q.cancel(job.id)
    assert q.get(job.id).state is S.CANCELLED
    with pytest.raises(JobStateError, match="cannot be cancelled"):
        q.cancel(job.id)
    assert q.retry(job.id).state is S.QUEUED  # no .dat yet: plan again
    with pytest.raises(JobStateError, match="only failed, cancelled or interrupted"):
        q.retry(job.id)


def test_retry_from_course_needs_the_dat_and_a_course_in_range(q, mesh):
    job = q.add(mesh)
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        q.transition(job.id, s, "step")
    q.update(job.id, total_courses=40, last_course=17)
    q.transition(job.id, S.FAILED, "yarn break at course 17")
    with pytest.raises(InputError, match="no .dat"):
        q.retry(job.id, from_course=17)
    q.update(job.id, artefacts={"dat": "program.dat"})
    (q.folder(job) / "program.dat").write_bytes(b"x")
    with pytest.raises(InputError, match="outside 0..39"):
        q.retry(job.id, from_course=40)
    again = q.retry(job.id, from_course=17)
    assert again.state is S.PLANNED and again.start_course == 17


def test_recover_marks_held_jobs_interrupted_and_keeps_others(q, mesh):
    jobs = [q.add(mesh, name=f"j{i}") for i in range(5)]
    q.transition(jobs[0].id, S.PLANNING, "x")
    for s in (S.PLANNING, S.PLANNED):
        q.transition(jobs[1].id, s, "x")
    for s in (S.PLANNING, S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING):
        q.transition(jobs[2].id, s, "x")
    q.update(jobs[2].id, last_course=12)
    got = q.recover_interrupted("worker restarted")
    assert sorted(j.id for j in got) == [jobs[0].id, jobs[2].id]
    assert q.get(jobs[2].id).state is S.INTERRUPTED
    assert "at course 12" in q.get(jobs[2].id).reason
    assert q.get(jobs[1].id).state is S.PLANNED and q.get(jobs[3].id).state is S.QUEUED


def test_pause_resume_and_log(q):
    assert not q.paused
    q.pause("machine fault")
    assert q.paused and q.pause_reason == "machine fault"
    q.resume()
    assert not q.paused
    msgs = [e.message for e in q.logs()]
    assert msgs == ["queue paused: machine fault", "queue resumed: resumed by the operator"]
    assert q.logs(after=q.logs()[0].id)[0].message.startswith("queue resumed")


def test_machine_status_round_trip(q):
    assert q.machine_status() is None
    q.set_machine_status({"link": "idle", "course": 3})
    assert q.machine_status()[1] == {"link": "idle", "course": 3}


def test_migration_from_version_1_keeps_jobs_postgres(tmp_path, pg_url):
    import psycopg

    from station.queue.engines.postgres import migrate as pg_migrate

    with psycopg.connect(pg_url, autocommit=True) as conn:
        assert pg_migrate(conn, "test", target=1) == 0
        conn.execute("INSERT INTO jobs (name, folder, mesh, params, state, position, created, "
                     "updated) VALUES ('old', '00001-old', 'mesh.obj', '{}', 'queued', 1, 0, 0)")
    with JobQueue(tmp_path / "data", url=pg_url) as q:
        assert [(j.name, j.station, j.hashes) for j in q.jobs()] == [("old", None, {})]
        q.log("test", "log table exists after migration")
        assert q.add(_tiny(tmp_path)).id == 2  # the id sequence continues after the old row
    with psycopg.connect(pg_url) as conn:
        assert conn.execute("SELECT version FROM knit_schema").fetchone()[0] == SCHEMA_VERSION


def _tiny(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return p


def test_both_engines_have_the_same_tables_and_columns(tmp_path, pg_url):
    import psycopg

    JobQueue(tmp_path / "a").close()
    JobQueue(tmp_path / "b", url=pg_url).close()
    conn = sqlite3.connect(tmp_path / "a" / "queue.sqlite3")
    lite = {t: [r[1] for r in conn.execute(f"PRAGMA table_info({t})")] for (t,) in
            conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT "
                         "LIKE 'sqlite_%'")}
    conn.close()
    with psycopg.connect(pg_url) as pg:
        cols = pg.execute("SELECT table_name, column_name FROM information_schema.columns "
                          "WHERE table_schema = 'public' AND table_name <> 'knit_schema' "
                          "ORDER BY table_name, ordinal_position").fetchall()
    post: dict[str, list[str]] = {}
    for table, column in cols:
        post.setdefault(table, []).append(column)
    assert post == lite and "stations" in lite


def test_newer_or_foreign_postgres_database_is_refused(tmp_path, pg_url):
    import psycopg

    with psycopg.connect(pg_url, autocommit=True) as conn:
        conn.execute("CREATE TABLE x (a int)")
    with pytest.raises(QueueSchemaError, match="not a knit-station queue"):
        JobQueue(tmp_path / "data", url=pg_url)
    with psycopg.connect(pg_url, autocommit=True) as conn:
        conn.execute("DROP TABLE x")
    JobQueue(tmp_path / "data", url=pg_url).close()
    with psycopg.connect(pg_url, autocommit=True) as conn:
        conn.execute("UPDATE knit_schema SET version = version + 1")
    with pytest.raises(QueueSchemaError, match="schema version"):
        JobQueue(tmp_path / "data", url=pg_url)


def test_migration_from_version_1_keeps_jobs(tmp_path, mesh):
    root = tmp_path / "data"
    (root / "jobs").mkdir(parents=True)
    conn = sqlite3.connect(root / "queue.sqlite3", isolation_level=None)
    migrate(conn, "test", target=1)
    conn.execute("INSERT INTO jobs (name, folder, mesh, params, state, position, created, "
                 "updated) VALUES ('old', '00001-old', 'mesh.obj', '{}', 'queued', 1, 0, 0)")
    conn.close()
    with JobQueue(root) as q:
        assert [j.name for j in q.jobs()] == ["old"]
        q.log("test", "log table exists after migration")
    conn = sqlite3.connect(root / "queue.sqlite3")
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    conn.close()


def test_newer_or_foreign_database_is_refused(tmp_path):
    root = tmp_path / "data"
    root.mkdir()
    conn = sqlite3.connect(root / "queue.sqlite3")
    conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    conn.close()
    with pytest.raises(QueueSchemaError, match="schema version"):
        JobQueue(root)
    other = tmp_path / "other"
    other.mkdir()
    conn = sqlite3.connect(other / "queue.sqlite3")
    conn.execute("CREATE TABLE x (a)")
    conn.close()
    with pytest.raises(QueueSchemaError, match="not a knit-station queue"):
        JobQueue(other)


_RACER = textwrap.dedent("""
    import sys
    from station.jobs import JobState, JobStateError
    from station.queue import JobQueue
    q = JobQueue(sys.argv[1], url=sys.argv[3] or None)
    won = []
    for job in q.jobs():
        try:
            q.transition(job.id, JobState.PLANNING, "claimed by " + sys.argv[2],
                         expect=JobState.QUEUED)
            won.append(job.id)
        except JobStateError:
            pass
        q.log("racer", sys.argv[2] + " looked at " + str(job.id))
    print(" ".join(map(str, won)))
""")


def test_two_processes_share_the_queue_without_double_claims(q, mesh, tmp_path):
    ids = [q.add(mesh, name=f"j{i}").id for i in range(30)]
    script = tmp_path / "racer.py"
    script.write_text(_RACER)
    url = "" if q.engine == "sqlite" else q.url.target
    procs = [subprocess.Popen([sys.executable, str(script), str(q.data_root), f"p{i}", url],
                              stdout=subprocess.PIPE, text=True, cwd=ROOT) for i in range(2)]
    outs = [p.communicate(timeout=60)[0].split() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    claimed = [int(x) for out in outs for x in out]
    assert sorted(claimed) == ids  # every job claimed exactly once across both processes
    assert all(j.state is S.PLANNING for j in q.jobs())
    assert len([e for e in q.logs() if e.source == "racer"]) == 60
