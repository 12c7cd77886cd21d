"""``.dat`` codec figures: encode and decode seconds (median) and peak memory.

Workload (issue 5): a 200-needle tube knitted in the round for 1500 courses, about 600k
knitout lines. Each stage runs in a fresh subprocess so its peak RSS is its own; the parse of
the knitout text is timed on its own and included in "encode from text".

    .venv/bin/python benchmarks/dat.py [--needles 200] [--courses 1500] [--repeat 3]

Targets: encode <= 2 s and <= 150 MB, decode <= 2 s and <= 150 MB. Wall times on a shared
machine vary with its load; the CPU figure (process time) is steadier.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def tube_knitout(needles: int, courses: int) -> str:
    """A tube in the round: front rightward, back leftward, carrier 3 on the hook."""
    lines = [";!knitout-2", ";;Machine: SWG091N2", ";;Carriers: 1 2 3 4 5 6 7 8 9 10",
             ";;Position: Center", "inhook 3", "x-stitch-number 5"]
    front = [f"knit + f{n} 3" for n in range(1, needles + 1)]
    back = [f"knit - b{n} 3" for n in range(needles, 0, -1)]
    for course in range(courses):
        lines.extend(front)
        if course == 0:
            lines.append("releasehook 3")
        lines.extend(back)
    lines.append("outhook 3")
    lines.extend(f"drop f{n}" for n in range(1, needles + 1))
    lines.extend(f"drop b{n}" for n in range(1, needles + 1))
    return "\n".join(lines) + "\n"


STAGE = r"""
import json, resource, sys, time
sys.path.insert(0, {root!r})
from planner.knitout import read_knitout
from drivers.shima import decode_dat, encode_dat
stage, src, dat = sys.argv[1:4]
t0 = time.perf_counter()
if stage == "parse":
    program = read_knitout(src)
elif stage == "encode":
    program = read_knitout(src)
    t1 = time.perf_counter()
    data = encode_dat(program)
    open(dat, "wb").write(data)
elif stage == "decode":
    data = open(dat, "rb").read()
    program = decode_dat(data)
t = time.perf_counter() - t0
cpu = time.process_time()
extra = {{"encode_only": time.perf_counter() - t1}} if stage == "encode" else {{}}
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(dict(seconds=t, cpu=cpu, rss_mb=rss, ops=len(program.instructions), **extra)))
"""


def run_stage(stage: str, src: Path, dat: Path) -> dict:
    code = STAGE.format(root=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code, stage, str(src), str(dat)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def baseline_rss() -> float:
    code = (f"import resource, sys; sys.path.insert(0, {str(ROOT)!r}); "
            "import drivers.shima, planner.knitout; "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return float(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--needles", type=int, default=200)
    parser.add_argument("--courses", type=int, default=1500)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        src, dat = Path(tmp) / "tube.k", Path(tmp) / "tube.dat"
        text = tube_knitout(args.needles, args.courses)
        src.write_text(text)
        lines = text.count("\n")
        print(f"workload: {args.needles}-needle tube, {args.courses} courses, {lines} knitout "
              f"lines, {len(text) / 1e6:.1f} MB text")
        print(f"python + imports alone: {baseline_rss():.0f} MB max RSS")
        results = {}
        for stage in ("parse", "encode", "decode"):
            runs = [run_stage(stage, src, dat) for _ in range(args.repeat)]
            results[stage] = runs
            secs = statistics.median(r["seconds"] for r in runs)
            cpu = statistics.median(r["cpu"] for r in runs)
            rss = max(r["rss_mb"] for r in runs)
            extra = ""
            if stage == "encode":
                enc = statistics.median(r["encode_only"] for r in runs)
                extra = f"  (of which encode_dat {enc:.2f} s)"
            print(f"{stage:<7} median {secs:6.2f} s wall, {cpu:5.2f} s CPU (process, incl. "
                  f"imports) over {args.repeat}  max RSS {rss:4.0f} MB{extra}")
        print(f".dat size: {dat.stat().st_size} bytes")
        enc = statistics.median(r["seconds"] for r in results["encode"])
        dec = statistics.median(r["seconds"] for r in results["decode"])
        print(f"vs target 2 s: encode (parse + encode_dat) {enc / 2:.2f}x, decode {dec / 2:.2f}x;"
              " reference converter ~10 s / 150 MB")


if __name__ == "__main__":
    main()
