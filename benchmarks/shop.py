"""A shop on one queue: S real ``knit-station worker --station`` processes (each with its
bundled simulator at full speed) take J small planned jobs (a 4-stitch tube) from one
throw-away PostgreSQL; then the same with K kill -9s of random stations during the run (a
random busy one where there is one, so that each kill orphans a job; each
killed station is started again, under its name, once its lease has passed, and the benchmark
retries every interrupted job from its course, as an operator would); and SQLite with one
station as the baseline.

Figures per run: jobs per minute (done jobs over the time from the first claim to the last
done), claim latency (a station's previous job done -> its next claim, from the queue's
history: push wake-up + look + claim transaction; median, p95), jobs lost (not done at the
end), jobs knitted twice (more than one ``done`` in a job's history), and with kills: how long
each orphaned job took to become ``interrupted`` after its station was killed (max; must be
within the lease plus one heartbeat period, a third of the lease).

Issue 15's figures are 20 stations x 500 jobs with 10 kills; on a small machine scale down
with ``--stations``, ``--jobs`` and ``--kills`` (the printed header says what ran).
Usage: .venv/bin/python -m benchmarks.shop [--stations 20] [--jobs 500] [--kills 10]
       [--lease 5] [--courses 10] [--only postgresql|postgresql-kills|sqlite] [--seed 1]
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the throw-away PostgreSQL server, planned jobs

from station.jobs import JobState  # noqa: E402
from station.queue import JobQueue  # noqa: E402

S = JobState


@dataclass
class RunResult:
    name: str
    stations: int
    jobs: int
    kills: int
    seconds: float = 0.0
    done: int = 0
    lost: int = 0
    twice: int = 0
    claim_latency: list[float] = field(default_factory=list)
    orphans: int = 0
    reclaim: list[float] = field(default_factory=list)  # kill -> interrupted, per orphan
    retried: int = 0


def add_jobs(root: Path, url: str | None, n: int, courses: int) -> list[int]:
    from worker_proc import add_planned_tubes

    mesh = root.parent / "tube.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with JobQueue(root, url=url) as q:
        return add_planned_tubes(q, mesh, n, courses)


def start_station(cfg: Path, name: str, log: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "station.cli", "worker", "--config",
                             str(cfg), "--station", name, "--unattended"], cwd=ROOT,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=open(log, "ab"))


def stop_all(procs: dict[str, subprocess.Popen]) -> None:
    for p in procs.values():
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs.values():
        try:
            p.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def run_shop(name: str, url: str | None, stations: int, jobs: int, kills: int, lease: float,
             courses: int, seed: int, limit: float) -> RunResult:
    res = RunResult(name, stations, jobs, kills)
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(prefix="knit-shop-") as tmp:
        root = Path(tmp) / "shared"
        ids = add_jobs(root, url, jobs, courses)
        cfg = Path(tmp) / "c.toml"
        queue_line = f'queue = "{url}"\n' if url else ""
        cfg.write_text(f'data_root = "{root}"\n{queue_line}[machine]\nsim_speed = 0\n'
                       f"[worker]\npoll_seconds = 0.05\nlease = {lease}\n")
        names = [f"s{i:02d}" for i in range(stations)]
        log = Path(tmp) / "workers.log"
        q = JobQueue(root, url=url)
        t0 = time.time()
        procs = {n: start_station(cfg, n, log) for n in names}
        killed_at: dict[str, float] = {}  # station -> time of its kill (until restarted)
        orphan_seen: dict[int, float] = {}
        kill_times = sorted(rng.uniform(0.1, 0.7) for _ in range(kills))  # share of the jobs
        stop = threading.Event()

        def operator() -> None:
            """Retry interrupted jobs at once (the benchmark plays the operator)."""
            while not stop.wait(0.1):
                for job in q.jobs((S.INTERRUPTED,)):
                    if job.id not in orphan_seen:
                        orphan_seen[job.id] = time.time()
                        kill = killed_at.get(job.station or "")
                        if kill is not None:
                            res.reclaim.append(orphan_seen[job.id] - kill)
                    course = job.last_course if 0 < job.last_course < job.total_courses \
                        else None
                    try:
                        q.retry(job.id, from_course=course)
                        res.retried += 1
                    except Exception:  # noqa: BLE001 - retried on the next pass
                        pass

        helper = threading.Thread(target=operator, daemon=True)
        helper.start()
        try:
            deadline = time.monotonic() + limit
            while True:
                done = len(q.jobs((S.DONE,)))
                if done >= jobs or time.monotonic() > deadline:
                    break
                while kill_times and done >= kill_times[0] * jobs:
                    kill_times.pop(0)
                    busy = [j.station for j in q.jobs((S.KNITTING, S.TRANSFERRING))
                            if j.station in procs and j.station not in killed_at]
                    victim = rng.choice(busy or [n for n in names if n not in killed_at])
                    os.killpg(procs[victim].pid, signal.SIGKILL)
                    procs[victim].wait()
                    killed_at[victim] = time.time()
                for n, at in list(killed_at.items()):  # back after its lease has passed
                    if time.time() - at > lease + 2:
                        procs[n] = start_station(cfg, n, log)
                        del killed_at[n]
                time.sleep(0.1)
        finally:
            stop.set()
            helper.join()
            stop_all(procs)
        res.seconds = time.time() - t0
        changes = [h for i in ids for h in q.history(i)]
        res.done = sum(q.get(i).state is S.DONE for i in ids)
        res.lost = jobs - res.done
        res.twice = sum([h.new for h in q.history(i)].count(S.DONE) > 1 for i in ids)
        res.orphans = len(orphan_seen)
        claims = sorted((h.at, h.station) for h in changes if h.new is S.TRANSFERRING and
                        h.reason.startswith("claimed by station"))
        dones = sorted((h.at, h.station) for h in changes if h.new is S.DONE)
        for at, st in claims:
            before = [d for d, s in dones if s == st and d <= at]
            if before:
                res.claim_latency.append(at - before[-1])
        if claims and dones:
            res.seconds = dones[-1][0] - claims[0][0]
        q.close()
        if res.lost:
            tail = log.read_text(errors="replace").strip().splitlines()[-5:]
            print(f"  worker log tail: {tail}", file=sys.stderr)
    return res


def pct(values: list[float], p: float) -> float:
    if not values:
        return float("nan")
    v = sorted(values)
    return v[min(len(v) - 1, int(round(p / 100 * (len(v) - 1))))]


def report(r: RunResult, lease: float) -> None:
    rate = r.done / r.seconds * 60 if r.seconds > 0 else 0.0
    lat = r.claim_latency
    median = statistics.median(lat) * 1e3 if lat else float("nan")
    print(f"{r.name:<18} {r.stations:>3} st {r.jobs:>4} jobs {r.kills:>2} kills: "
          f"{rate:7.1f} jobs/min, claim latency median {median:6.1f} ms "
          f"p95 {pct(lat, 95) * 1e3:6.1f} ms, lost {r.lost}, knitted twice {r.twice}"
          + (f", orphans {r.orphans} (retried {r.retried}), reclaimed within "
             f"{max(r.reclaim):.1f} s (lease {lease:g} s + beat {lease / 3:.1f} s)"
             if r.reclaim else (", orphans 0" if r.kills else "")))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stations", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=500)
    ap.add_argument("--kills", type=int, default=10)
    ap.add_argument("--lease", type=float, default=5.0)
    ap.add_argument("--courses", type=int, default=10, help="tube courses per job (small jobs)")
    ap.add_argument("--only", choices=("postgresql", "postgresql-kills", "sqlite"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--limit", type=float, default=900.0, help="seconds per run at most")
    args = ap.parse_args()
    import pgserver

    print(f"shop benchmark: {args.stations} stations x {args.jobs} jobs ({args.courses}-course "
          f"tubes), {args.kills} kill -9s, lease {args.lease:g} s; SQLite: 1 station; "
          f"{os.cpu_count()} CPUs")
    runs = [args.only] if args.only else ["postgresql", "postgresql-kills", "sqlite"]
    server = None
    try:
        for name in runs:
            url = None
            if name.startswith("postgresql"):
                if server is None:
                    why = pgserver.why_unavailable()
                    if why:
                        print(f"{name}: skipped: {why}")
                        continue
                    server = pgserver.start_server(max_connections=4 * args.stations + 20)
                url = server.create_database(f"shop_{name.replace('-', '_')}")
            stations = 1 if name == "sqlite" else args.stations
            kills = args.kills if name == "postgresql-kills" else 0
            r = run_shop(name, url, stations, args.jobs, kills, args.lease, args.courses,
                         args.seed, args.limit)
            report(r, args.lease)
    finally:
        if server is not None:
            server.stop()


if __name__ == "__main__":
    main()
