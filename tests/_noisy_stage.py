"""A planning stage for the child-process tests: prints on stdout and stderr (as a planner
warning would) and writes a .dat-named file. In its own module so a spawned child imports it."""

from __future__ import annotations

import sys

from station.stages import PlanOutcome


def noisy_stage(request, progress):
    print("stdout line from the planning child")
    print("stderr line from the planning child", file=sys.stderr)
    (request.folder / "program.dat").write_bytes(b"dat")
    progress("plan", 1.0, "done")
    return PlanOutcome(artefacts={"dat": "program.dat"}, total_courses=3)
