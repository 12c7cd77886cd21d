"""The operator UI over a shift: N small jobs (default 50) run through the app's own worker on
the bundled simulator at full speed while the operator switches screens; prints key-to-screen
latency (median, p95: from the key press until the new screen is current and drawn), widget
and watcher counts and RSS at the start and at the end.

Targets (issue 12): p95 <= 200 ms, RSS growth <= 10 %, widget and watcher counts flat.
Jobs are a 10-course sample tube encoded to .dat, planned in a spawned child process as the
real worker does (``--inline`` plans in the worker thread; ``--planner`` runs the real
planner on the bundled sleeve instead, about 3 s a job).
Usage: .venv/bin/python -m benchmarks.tui_soak [--jobs 50] [--inline] [--planner]
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from textual import events

from station.data import DEMO_MESH
from station.stages import PlanOutcome

# F1-F4: the screen keys that work from anywhere (the planner gives its mesh field the focus,
# where 1-4 are typed into the field)
SCREENS = {"f1": "MachineScreen", "f2": "QueueScreen", "f3": "PlannerScreen",
           "f4": "LogScreen"}


def sample_tube(request, progress) -> PlanOutcome:
    """A 10-course knitout tube encoded by the real .dat encoder (no mesh planning)."""
    from drivers.shima import encode_dat
    from planner.knitout import parse_knitout
    from planner.profile import MachineProfile
    from simulators.passes import course_count, split_passes
    from simulators.samples import tube_program

    program = parse_knitout(tube_program(width=6, courses=10))
    (request.folder / "program.dat").write_bytes(encode_dat(program, MachineProfile()))
    progress("plan", 1.0, "sample tube")
    return PlanOutcome(artefacts={"dat": "program.dat"},
                       total_courses=course_count(split_passes(program)))


@dataclass
class SoakResult:
    jobs: int
    seconds: float
    latencies_ms: list[float]
    start_latencies_ms: list[float]  # switches before the first job (the same machine's pace)
    end_latencies_ms: list[float]  # the last round of switches, after every job
    start: object  # UiCounts after the first job
    end: object  # UiCounts after the last
    reads: int  # queue reads by the UI
    draws: dict[str, int]  # show() calls per screen

    @property
    def p95_ms(self) -> float:
        return statistics.quantiles(self.latencies_ms, n=20)[-1] if \
            len(self.latencies_ms) >= 2 else self.latencies_ms[0]


async def switch(pilot, key: str) -> float:
    """Press ``key``; milliseconds until its screen is current and drawn. The key goes in the
    way a terminal sends it (the driver's message queue); ``Pilot.press`` would also wait for
    every widget to go idle and for animations to end, which is not what an operator waits for
    (a progress bar animating made that up to 2 s while the screen was long drawn)."""
    app = pilot.app
    t0 = time.perf_counter()
    key_event = events.Key(key, None)
    key_event.set_sender(app)
    app._driver.send_message(key_event)
    while type(app.screen).__name__ != SCREENS[key] or app.screen._stale:
        assert time.perf_counter() - t0 < 10, f"{key}: still on {type(app.screen).__name__}"
        await asyncio.sleep(0.001)
    return 1000 * (time.perf_counter() - t0)


async def soak(app, pilot, n_jobs: int, mesh: Path, timeout: float = 900.0) -> SoakResult:
    """Queue ``n_jobs``, start the app's worker, switch screens until all are done."""
    from station.jobs import JobState
    from station.tui.health import ui_counts

    keys = list(SCREENS)
    app.action_start_worker()  # idle first: the start and end latencies see the same threads
    for key in keys * 2:  # every screen composed once, so the counts compare like with like
        await switch(pilot, key)
    start_lat = [await switch(pilot, k) for k in keys * 2]
    for i in range(n_jobs):
        app.queue.add(mesh, name=f"soak-{i:02d}")
    app.refresh_snapshot()
    t0 = time.monotonic()
    latencies: list[float] = []
    start = None
    i = 0

    def done() -> int:
        return sum(j.state is JobState.DONE for j in app.snapshot.jobs)

    while done() < n_jobs:
        assert time.monotonic() - t0 < timeout, f"soak: {done()} of {n_jobs} done in time"
        failed = [j for j in app.snapshot.jobs if j.state is JobState.FAILED]
        assert not failed, f"soak: job {failed[0].id} failed: {failed[0].reason}"
        if start is None and done() >= 1:
            start = ui_counts(app)
        latencies.append(await switch(pilot, keys[i % 4]))
        i += 1
        await pilot.pause(0.05)
    seconds = time.monotonic() - t0
    await pilot.pause(0.5)  # the last updates drawn
    end_lat = [await switch(pilot, k) for k in keys * 3]
    end = ui_counts(app)
    draws = {type(s).__name__: s.draws for stack in app._screen_stacks.values() for s in stack
             if hasattr(s, "draws")}
    return SoakResult(n_jobs, seconds, latencies, start_lat, end_lat, start or end, end,
                      app.reads, draws)


def make_app(root: Path, inline: bool, planner: bool):
    from station.config import StationConfig
    from station.queue import JobQueue
    from station.session_link import open_machine
    from station.stages import InlinePlanRunner, ProcessPlanRunner, plan_job
    from station.tui.app import KnitStationApp
    from station.worker import Worker, WorkerOptions

    cfg = StationConfig(data_root=root / "data", sim_speed=0)

    def factory(queue: JobQueue) -> Worker:
        return Worker(queue, plan=plan_job if planner else sample_tube,
                      runner=InlinePlanRunner() if inline else ProcessPlanRunner(output="out.log"),
                      connect=lambda: open_machine(cfg),
                      options=WorkerOptions())  # the production pace (cfg defaults)

    return KnitStationApp(cfg, worker_factory=factory, poll_interval=0.25)


async def main_async(args) -> SoakResult:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        app = make_app(root, args.inline, args.planner)
        async with app.run_test(size=(80, 24)) as pilot:
            result = await soak(app, pilot, args.jobs, DEMO_MESH)
            app.action_stop_worker()
            await app.workers.wait_for_complete()
        return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=50)
    parser.add_argument("--inline", action="store_true", help="plan in the worker thread")
    parser.add_argument("--planner", action="store_true", help="the real planner (sleeve)")
    args = parser.parse_args()
    r = asyncio.run(main_async(args))
    lat = sorted(r.latencies_ms)
    print(f"{r.jobs} jobs in {r.seconds:.1f} s; {len(lat)} screen switches during the soak")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"key-to-screen latency during the soak: median {statistics.median(lat):.1f} ms, "
          f"p95 {r.p95_ms:.1f} ms, max {lat[-1]:.1f} ms")
    print(f"  before the first job: median {statistics.median(r.start_latencies_ms):.1f} ms; "
          f"after the last: median {statistics.median(r.end_latencies_ms):.1f} ms, "
          f"max {max(r.end_latencies_ms):.1f} ms")
    growth = 100 * (r.end.rss_mb / r.start.rss_mb - 1)
    print(f"RSS: {r.start.rss_mb:.1f} MiB after the first job -> {r.end.rss_mb:.1f} MiB at the "
          f"end ({growth:+.1f} %)")
    print(f"widgets {r.start.widgets} -> {r.end.widgets}, watchers {r.start.watchers} -> "
          f"{r.end.watchers}; queue reads {r.reads}; draws {r.draws}")


if __name__ == "__main__":
    main()
