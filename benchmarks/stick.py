"""USB-stick export figures: seconds (median) to check a program and to write it to a folder.

Workload: ``benchmarks.dat``'s tube in the round (default 200 needles, 300 courses), encoded
once; then ``--repeat`` exports into a fresh temporary folder (``folder://``-style, no mount
check): the check before writing (decode, options, virtual bed) and the write (stick writer:
temporary name, fsync, read-back, rename; then the manifest) are timed apart. A real stick is
slower to write than the station's disk; the check's time does not depend on the stick.

    .venv/bin/python -m benchmarks.stick [--needles 200] [--courses 300] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.dat import tube_knitout
from drivers.shima import encode_dat
from drivers.transports.usb_drive import write_to_drive
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile
from station.stick.export import export_program
from station.stick.verify import verify_dat


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--needles", type=int, default=200)
    ap.add_argument("--courses", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    profile = MachineProfile()
    data = encode_dat(parse_knitout(tube_knitout(args.needles, args.courses)), profile)
    checks, check_cpu, writes, totals = [], [], [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        facts = verify_dat(data, profile, source="tube")
        checks.append(time.perf_counter() - t0)
        check_cpu.append(time.process_time() - c0)
        with tempfile.TemporaryDirectory(prefix="knit-stick-") as tmp:
            t0 = time.perf_counter()
            write_to_drive(data, Path(tmp), "tube.dat")
            writes.append(time.perf_counter() - t0)
        with tempfile.TemporaryDirectory(prefix="knit-stick-") as tmp:
            t0 = time.perf_counter()
            export_program(data, Path(tmp), "tube.dat", profile=profile, source="tube",
                           require_mount=False)
            totals.append(time.perf_counter() - t0)
    print(f"program: {args.needles} needles x {args.courses} courses, {len(data)} bytes .dat, "
          f"{facts.courses} machine courses")
    print(f"check (decode, options, virtual bed)  median {statistics.median(checks):.3f} s "
          f"({statistics.median(check_cpu):.3f} s CPU: steadier on a shared machine)")
    print(f"write (stick writer)                  median {statistics.median(writes):.3f} s")
    print(f"export (check + write + manifest)     median {statistics.median(totals):.3f} s")


if __name__ == "__main__":
    main()
