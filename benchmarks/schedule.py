"""Scheduler benchmark beside AutoKnit's figures (issue 4).

For each knit graph: nodes, machine stitches, carriage passes, transfers, max |rack|, schedule
seconds (median of 5 runs, scheduling only), and the seconds of the virtual-bed check plus the
fidelity proof (one run; every program is checked and proved, a failure stops the script).
Graphs: ``../shared/knitgraphs/{sock-cut,elbow}.txt`` (AutoKnit measured them), every
``*.txt`` under ``benchmarks/knitgraphs/``, the s2-planned meshes kept as test data
(``tests/data/schedule-*.txt``), every ``out/**/knitgraph.txt`` the ``plan`` command wrote,
and a generated 3178-node branching tube (``generators.cactus``) beside AutoKnit's 3182-node
graph. Both finishes are run: ``bind-off`` (the default, which AutoKnit
does not have) and ``waste`` (waste yarn then drop, what AutoKnit's programs end with).

Run: ``.venv/bin/python benchmarks/schedule.py [--profile FILE] [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.knitgraph import read_knitgraph  # noqa: E402
from planner.knitgraph.graph import KnitGraph  # noqa: E402
from planner.profile import MachineProfile, load_profile  # noqa: E402
from planner.schedule import ScheduleError, schedule_knitgraph  # noqa: E402
from planner.schedule import generators as gen  # noqa: E402
from planner.schedule.fidelity import check_program, prove_fidelity  # noqa: E402

SHARED = ROOT / "tests" / "data" / "knitgraphs"  # the paper author's AutoKnit graphs
# AutoKnit's scheduler on the same graphs (issue 4): seconds, passes, transfers, max |rack|
AUTOKNIT = {
    "sock-cut": (0.17, 123, 81, 2),
    "elbow": (2.2, 162, 56, 2),
    "cactus-3178 (generated)": (24.0, 870, 5294, 6),  # AutoKnit's graph had 3182 nodes
}


def graphs() -> list[tuple[str, KnitGraph]]:
    out = [(name, read_knitgraph(SHARED / f"{name}.txt")) for name in ("sock-cut", "elbow")]
    for path in sorted((ROOT / "benchmarks" / "knitgraphs").glob("*.txt")):
        out.append((path.stem, read_knitgraph(path)))
    for path in sorted((ROOT / "tests" / "data").glob("schedule-*.txt")):  # s2-planned meshes
        out.append((path.stem.removeprefix("schedule-") + " (s2)", read_knitgraph(path)))
    for path in sorted((ROOT / "out").glob("**/knitgraph.txt")):
        out.append((str(path.parent.relative_to(ROOT / "out")), read_knitgraph(path)))
    out.append(("cactus-3178 (generated)", gen.cactus(64, 28, 24, 26)))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", help="machine profile TOML (default SWG091N2)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    profile: MachineProfile = load_profile(args.profile)
    print(f"profile {profile.model}: {profile.needles} needles, rack limit ±{profile.rack_limit},"
          f" sliders {'yes' if profile.sliders else 'no'}")
    head = (f"{'graph':<26} {'finish':<8} {'nodes':>5} {'stitch':>6} {'passes':>6} {'xfers':>5} "
            f"{'rack':>4} {'sched s':>8} {'check s':>7} | {'AutoKnit s/passes/xfers/rack':<28}"
            f" {'speed-up':>8}")
    print(head)
    print("-" * len(head))
    for name, g in graphs():
        for finish in ("bind-off", "waste"):
            times = []
            try:
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    result = schedule_knitgraph(g, profile, finish=finish)
                    times.append(time.perf_counter() - t0)
            except ScheduleError as exc:  # e.g. a planned graph with a helix
                print(f"{name:<26} {finish:<8} {g.n:>5} refused: {str(exc)[:70]}")
                continue
            t0 = time.perf_counter()
            fabric = check_program(result.program, profile)
            prove_fidelity(g, result.program, profile, fabric=fabric)
            check_s = time.perf_counter() - t0
            med = statistics.median(times)
            ak = AUTOKNIT.get(name)
            ak_text = f"{ak[0]:g} / {ak[1]} / {ak[2]} / {ak[3]}" if ak else "-"
            speed = f"{ak[0] / med:7.0f}x" if ak else "-"
            print(f"{name:<26} {finish:<8} {g.n:>5} {result.stitches:>6} {result.passes:>6} "
                  f"{result.transfers:>5} {result.max_rack:>4} {med:>8.4f} {check_s:>7.3f} | "
                  f"{ak_text:<28} {speed:>8}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
