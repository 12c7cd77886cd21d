"""CLI start-up cost: CPU seconds and peak RSS of ``knit-station --help``, ``queue list`` and
``mesh`` (the bundled sleeve), each in a fresh process as an operator runs it.

Target (issue 14): ``--help`` ≤ 0.25 s CPU; ``--help`` and ``queue list`` load neither SciPy nor
Textual (``tests/test_cli_startup.py`` checks the modules). Medians of ``--repeat`` runs.

Run: ``.venv/bin/python -m benchmarks.startup [--repeat 7]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLI = Path(sys.executable).with_name("knit-station")


def measure(argv: list[str]) -> tuple[float, float]:
    """(CPU seconds, peak RSS in MB) of one child running ``knit-station ARGV`` (``wait4``'s
    rusage: ru_maxrss is in KiB on Linux)."""
    pid = os.fork()
    if pid == 0:  # the child: run the command with its output discarded
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        os.execv(str(CLI), [str(CLI), *argv])
    _, status, usage = os.wait4(pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"knit-station {' '.join(argv)} failed")
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as root:
        cases = {"--help": ["--help"], "queue list": ["queue", "--data-root", root, "list"],
                 "mesh sleeve": ["mesh", str(ROOT / "station" / "data" / "sleeve.obj")]}
        print(f"{'command':<12} {'CPU s (median)':>15} {'RSS MB (median)':>16}")
        for name, argv in cases.items():
            runs = [measure(argv) for _ in range(args.repeat)]
            cpu = statistics.median(r[0] for r in runs)
            rss = statistics.median(r[1] for r in runs)
            print(f"{name:<12} {cpu:15.3f} {rss:16.1f}")


if __name__ == "__main__":
    main()
