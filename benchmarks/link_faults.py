"""Uploads that finish (issue 13): transfers of 1–5 MB, each in ONE ``knit-station send``
(the CLI, a child process) to a ``knit-sim`` process over TCP that corrupts and loses bytes
and cuts the connection every 20 kB. Every transfer must end byte-identical in the machine's
store; the figure is goodput (file bytes / wall time of the send), resumes and resyncs, as
medians and extremes.

Usage: .venv/bin/python -m benchmarks.link_faults [--count 100] [--min-mb 1] [--max-mb 5]
       [--corrupt 0.01] [--drop 0.01] [--cut 20000] [--seed 0]
The issue's figure is --count 100 at 1 % + 1 % and 20 kB cuts; on a small shared machine that
takes hours, so run a smaller --count (and say so next to the figure).
"""

from __future__ import annotations

import argparse
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the test helper that starts knit-sim

from simproc import launch  # noqa: E402


def knitout_of_size(size: int, rng: random.Random) -> bytes:
    """A valid knitout text of about ``size`` bytes (the machine commits only programs);
    random comments keep every transfer's content different."""
    from simulators.samples import tube_program

    body = tube_program(6, max(1, size // 147)).encode()
    pad = size - len(body)
    tail = b"".join(f";{rng.getrandbits(64):016x}\n".encode() for _ in range(max(0, pad) // 18))
    return body + tail


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--min-mb", type=float, default=1.0)
    ap.add_argument("--max-mb", type=float, default=5.0)
    ap.add_argument("--corrupt", type=float, default=0.01)
    ap.add_argument("--drop", type=float, default=0.01)
    ap.add_argument("--cut", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store"
        proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(store), "--corrupt",
                           str(args.corrupt), "--drop", str(args.drop), "--disconnect-every",
                           str(args.cut), "--seed", str(args.seed))
        try:
            for i in range(args.count):
                size = int(rng.uniform(args.min_mb, args.max_mb) * 1e6)
                path = Path(tmp) / f"t{i:03d}.k"
                path.write_bytes(knitout_of_size(size, rng))
                t0 = time.perf_counter()
                run = subprocess.run([sys.executable, "-m", "station.cli", "send", str(path),
                                      "--port", url, "--no-verify", "--retries", "8"],
                                     cwd=ROOT, capture_output=True, text=True)
                seconds = time.perf_counter() - t0
                held = store / path.name
                same = held.is_file() and held.read_bytes() == path.read_bytes()
                found = re.search(r", (\d+) resumes, (\d+) resyncs, (\d+) malformed", run.stdout)
                resumes, resyncs = (int(found.group(1)), int(found.group(2))) if found else (0, 0)
                rows.append((path.stat().st_size, seconds, run.returncode, same, resumes,
                             resyncs))
                print(f"{i + 1:3d}/{args.count}: {path.stat().st_size / 1e6:.2f} MB in "
                      f"{seconds:6.1f} s = {path.stat().st_size / seconds / 1e3:6.1f} kB/s, exit "
                      f"{run.returncode}, identical {same}, {resumes} resumes, {resyncs} "
                      "resyncs" + ("" if run.returncode == 0 else f": {run.stderr.strip()[-200:]}"),
                      flush=True)
        finally:
            proc.terminate()
            proc.wait(10)
    ok = [r for r in rows if r[2] == 0 and r[3]]
    goodput = [r[0] / r[1] / 1e3 for r in rows]
    print(f"\n{len(ok)} of {len(rows)} transfers byte-identical in one send each "
          f"({args.corrupt:.1%} corruption, {args.drop:.1%} loss, a cut every {args.cut} B)")
    print(f"goodput kB/s: median {statistics.median(goodput):.1f}, min {min(goodput):.1f}, "
          f"max {max(goodput):.1f}; resumes per transfer median "
          f"{statistics.median(r[4] for r in rows):.0f}, max {max(r[4] for r in rows)}")
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
