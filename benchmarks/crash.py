"""Crash figure (issue 13): kill -9 of a real ``knit-station worker`` at random points while it
sends to and knits on an external machine (a ``knit-sim`` process over TCP), restart it each
time, and check: 0 jobs lost (every job done), 0 knitted twice (the machine's own journal: one
start and one finish per program), and every reconciled state equal to the machine's (the
verdict the restarted worker logged names the state and file the machine reported, checked
against a status read right after the kill).

Usage: .venv/bin/python -m benchmarks.crash [--kills 50] [--jobs 30] [--speed 150] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the test helpers that make a planned job

from simproc import launch, stop  # noqa: E402
from worker_proc import S, journal, planned_job, start_worker  # noqa: E402

from drivers.session import MachineSession, open_port  # noqa: E402
from station.queue import JobQueue  # noqa: E402
from station.worker import data_root_lock_holder  # noqa: E402

VERDICT = re.compile(r"job (\d+) \S+: worker restarted after a crash \(was (\w+)\)(.*)")


def machine_report(url: str) -> dict:
    with MachineSession(open_port(url), port=url) as s:
        s.connect()
        return s.status().to_dict()


def wait_until_busy(root: Path, proc: subprocess.Popen, limit: float = 30.0) -> None:
    """Until the worker holds a job on the machine (its start-up is not a point of interest)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and proc.poll() is None:
        with JobQueue(root) as q:
            if q.jobs((S.TRANSFERRING, S.READY, S.KNITTING)):
                return
        time.sleep(0.02)


def add_jobs(root: Path, tmp: Path, n: int) -> None:
    """``n`` more planned jobs (copies of job 1's program)."""
    with JobQueue(root) as q:
        first = q.get(1)
        dat = (q.folder(first) / "program.dat").read_bytes()
        for _ in range(n):
            job = q.add(q.folder(first) / first.mesh, name="tube")
            q.transition(job.id, S.PLANNING, "planned by the benchmark")
            (q.folder(job) / "program.dat").write_bytes(dat)
            q.transition(job.id, S.PLANNED, "planned by the benchmark",
                         artefacts={"dat": "program.dat"}, total_courses=first.total_courses)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=30)
    ap.add_argument("--speed", type=float, default=150.0, help="machine passes per second")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp_:
        tmp = Path(tmp_)
        cfg = planned_job(tmp, courses=40)
        root = tmp / "data"
        add_jobs(root, tmp, args.jobs - 1)
        log = tmp / "journal.jsonl"
        sim, url = launch("--tcp", "127.0.0.1:0", "--speed", str(args.speed), "--journal",
                          str(log))
        checks = mismatches = 0
        verdicts: Counter[str] = Counter()
        seen_log = 0
        try:
            for k in range(args.kills):
                with JobQueue(root) as q:
                    if not q.jobs((S.PLANNED, S.TRANSFERRING, S.READY, S.KNITTING)):
                        add_jobs(root, tmp, 5)  # keep the worker busy until the last kill
                proc = start_worker(cfg, url)
                wait_until_busy(root, proc)
                time.sleep(rng.uniform(0.0, 1.5))  # a random point of sending or knitting
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
                while data_root_lock_holder(root) is not None:
                    time.sleep(0.02)
                report = machine_report(url)
                with JobQueue(root) as q:
                    held = {j.id: j.state.value for j in
                            q.jobs((S.TRANSFERRING, S.READY, S.KNITTING))}
                # the next start reconciles; check its verdicts against this report
                proc = start_worker(cfg, url)
                time.sleep(0.1)
                deadline = time.monotonic() + 20
                while held and time.monotonic() < deadline:
                    with JobQueue(root) as q:
                        entries = q.logs(after=seen_log, limit=10000)
                    found = [e for e in entries if VERDICT.search(e.message)]
                    if len(found) >= len(held):
                        break
                    time.sleep(0.05)
                with JobQueue(root) as q:
                    entries = q.logs(after=seen_log, limit=10000)
                seen_log = entries[-1].id if entries else seen_log
                for e in entries:
                    got = VERDICT.search(e.message)
                    if not got:
                        continue
                    checks += 1
                    name = f"job{int(got.group(1)):05d}.dat"
                    text = got.group(3)
                    ok = True
                    if report["file"] == name and report["state"] in ("knitting", "paused"):
                        ok = "following it" in text or "finished" in text
                        verdicts["follow"] += "following it" in text
                        verdicts["done"] += "finished" in text
                    elif report["file"] == name and report["state"] == "finished":
                        ok = "finished" in text or "sending it again" in text
                        verdicts["done" if "finished" in text else "resend"] += 1
                    else:
                        ok = "sending it again" in text or "machine state unknown" in text
                        verdicts["resend" if "again" in text else "unknown"] += 1
                    if not ok:
                        mismatches += 1
                        print(f"MISMATCH after kill {k + 1}: machine {report}, verdict "
                              f"{e.message}")
                os.killpg(proc.pid, signal.SIGKILL)  # the second kill of this round
                proc.wait(10)
                while data_root_lock_holder(root) is not None:
                    time.sleep(0.02)
                print(f"kill {k + 1}/{args.kills}: held {held or '-'}; machine "
                      f"{report['state']} {report['file']} course {report['course']}",
                      flush=True)
            final = subprocess.run([sys.executable, "-m", "station.cli", "worker", "--config",
                                    str(cfg), "--port", url, "--once"], cwd=ROOT,
                                   capture_output=True, text=True)
        finally:
            stop(sim)
        with JobQueue(root) as q:
            states = Counter(j.state.value for j in q.jobs())
            jobs = q.jobs()
        runs = journal(log)
        starts = Counter(r["file"] for r in runs if r["event"] == "start")
        finishes = Counter(r["file"] for r in runs if r["event"] == "finished")
        twice = [f for f in finishes if finishes[f] > 1 or starts[f] > 1]
        lost = [j.id for j in jobs if j.state is not S.DONE]
        not_knitted = [j.id for j in jobs if finishes[f"job{j.id:05d}.dat"] != 1]
        print(f"\n{2 * args.kills} kill -9 ({args.kills} at random points, {args.kills} right "
              f"after a restart's reconcile), {len(jobs)} jobs; final worker exit "
              f"{final.returncode}")
        print(f"jobs: {dict(states)}; lost {len(lost)} {lost[:10]}; knitted twice "
              f"{len(twice)} {twice[:10]}; done but not finished once on the machine "
              f"{len(not_knitted)}")
        print(f"reconciled verdicts checked against the machine's report: {checks}, "
              f"mismatches {mismatches}; {dict(verdicts)}")
        print(json.dumps({"kills": 2 * args.kills, "jobs": len(jobs), "lost": len(lost),
                          "twice": len(twice), "checks": checks, "mismatches": mismatches}))
        return 0 if not (lost or twice or not_knitted or mismatches) else 1


if __name__ == "__main__":
    sys.exit(main())
