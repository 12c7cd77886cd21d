"""End-to-end sweep over the open meshes (bundled, the garments, ../shared when present): the
whole product, through its CLI.

For every model of ``benchmarks.knitgraph.MODELS`` (start/end picked by ``model_ends``) and
every period factor F (course height = wale width = F × median edge length), it runs:

1. ``knit-station plan MESH --strategy s2 --start … --end …|--end-vertex … --out DIR``: exit
   code, wall seconds, and from ``report.json``: S2 helices (before → after), the share of
   edges within 10 % of their target for the written (relaxed) positions and for the raw
   level-set ones, the relaxation record (max slide in P, rows moved) and the schedule figures
   (passes, transfers, max |rack|);
2. the fidelity proof of ``program.k`` against ``knitgraph.txt`` (``planner.schedule.fidelity``;
   ``plan`` itself does not run it);
3. ``knit-station dat program.k -o program.dat`` then ``knit-station dat --decode program.dat``:
   the decoded program must keep every needle's and carrier's operation sequence
   (``drivers.shima.compare``);
4. ``knit-station send program.dat --port URL --start`` against one ``knit-sim --tcp`` process
   (``--fabric`` writes the fabric at the end of each job): the machine must report every
   course of the program knitted (what the demo's job checks) and the simulated fabric must
   equal the virtual-bed fabric of ``program.k`` (the fabric the fidelity proof accepted).

Fabric equality: the ``.dat`` does not keep the order of operations on different needles
within a pass, so loop ids may differ; each loop is named by (needle it was formed on, its
ordinal among the loops formed there) and the fabrics are equal when the loops (kind, carriers,
named parents) and the drops (needle, named loops) are equal as sets.

``--no-relax MODEL …`` also plans those models at the first factor with ``--no-relax`` and
says whether ``program.k`` is byte-identical and the graph topology equal.

Run: ``.venv/bin/python -m benchmarks.sweep [--factors 1 0.5] [--only sock cactus]``.
A failed step prints ``FAIL`` with its exit code and the last stderr line; later steps of that
case are skipped (``-``).
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from benchmarks.knitgraph import MODELS, SHARED, model_ends, model_mesh
from planner.knitgraph import read_knitgraph
from planner.knitout import read_knitout
from planner.profile import MachineProfile
from simulators.passes import course_count, split_passes

PY = sys.executable


@dataclass(frozen=True)
class Case:
    model: str
    mesh: Path
    factor: float
    period: float  # mm, course height = wale width
    start: tuple[int, ...]
    end: tuple[int, ...]
    end_vertex: list[int] | None
    time: str = "harmonic"  # plan --time (a garment's plan arguments say auto)

    def plan_argv(self, out: Path, relax: bool = True) -> list[str]:
        argv = ["plan", str(self.mesh), "--strategy", "s2",
                "--start", ",".join(map(str, self.start)),
                "--course-height", repr(self.period), "--wale-width", repr(self.period),
                "--time", self.time, "--no-render", "--out", str(out)]
        argv += (["--end", ",".join(map(str, self.end))] if self.end
                 else ["--end-vertex", ",".join(str(v) for v in self.end_vertex)])
        return argv + ([] if relax else ["--no-relax"])


@dataclass
class Outcome:
    case: Case
    figures: dict = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)  # "step: exit N: message"

    @property
    def ok(self) -> bool:
        return not self.failures


def cases(factors: list[float], names: set[str] | None = None) -> list[Case]:
    """One case per (model, factor), periods from the mesh's median edge length."""
    out = []
    for name, rel, how in MODELS:
        if names and name not in names:
            continue
        mesh = model_mesh(rel, how)
        start, end, vtx = model_ends(mesh, how)
        lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
        median = float(np.median(lengths))
        for f in factors:
            out.append(Case(name, SHARED / rel, f, f * median, tuple(start), tuple(end), vtx))
    return out


def cli(argv: list[str], timeout: float = 1800) -> tuple[int, float, str, str]:
    """``knit-station ARGV`` in a child: exit code, wall seconds, stdout, stderr."""
    t0 = time.perf_counter()
    try:
        p = subprocess.run([PY, "-m", "station.cli", *argv], capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, time.perf_counter() - t0, "", f"timed out after {timeout:g} s"
    return p.returncode, time.perf_counter() - t0, p.stdout, p.stderr


def _last_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else "(no output)"


def fabric_key(loops, drops) -> tuple[Counter, Counter]:
    """Loops and drops named by (needle, ordinal on that needle), independent of loop ids.

    ``loops`` are dicts or ``planner.knitout.fabric.Loop`` (needle, kind, carriers, parents)."""
    def get(obj, key):
        return obj[key] if isinstance(obj, dict) else getattr(obj, key)

    name: dict[int, tuple[str, int]] = {}
    count: Counter = Counter()
    for loop in loops:
        needle = str(get(loop, "needle"))
        name[get(loop, "id")] = (needle, count[needle])
        count[needle] += 1
    loop_set = Counter((name[get(lp, "id")], get(lp, "kind"), tuple(get(lp, "carriers")),
                        tuple(sorted(name[p] for p in get(lp, "parents")))) for lp in loops)
    drop_set = Counter((str(get(d, "needle")), tuple(sorted(name[i] for i in get(d, "loops"))))
                       for d in drops)
    return loop_set, drop_set


class Simulator:
    """One ``knit-sim --tcp 127.0.0.1:0 --speed 0 --fabric FILE`` child for the whole sweep."""

    def __init__(self, workdir: Path):
        self.fabric = workdir / "sim-fabric.json"
        self.proc = subprocess.Popen(
            [PY, "-m", "simulators.cli", "--tcp", "127.0.0.1:0", "--speed", "0", "--store",
             str(workdir / "sim-store"), "--fabric", str(self.fabric)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline().strip()
        if not line.startswith("port: "):
            self.proc.kill()
            raise RuntimeError(f"knit-sim printed no address: {line!r} "
                               f"{self.proc.stderr.read()}")
        self.url = line.removeprefix("port: ")

    def close(self) -> int:
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def run_case(case: Case, out: Path, sim: Simulator) -> Outcome:
    """Plan → fidelity → dat → decode → send and knit → fabric comparison for one case."""
    from drivers.shima.compare import carrier_sequences, needle_sequences
    from planner.schedule.fidelity import check_program, prove_fidelity

    res = Outcome(case)
    fig = res.figures
    rc, sec, _, err = cli(case.plan_argv(out))
    fig["plan_rc"], fig["plan_s"] = rc, sec
    report_path = out / "report.json"
    if report_path.is_file():
        rep = json.loads(report_path.read_text())
        ex = rep.get("extra", {})
        s2 = ex.get("s2", {})
        fig["helices"] = (s2.get("helices_before"), s2.get("helices_after"))
        fig["iterations"] = len(s2.get("iterations", [])) - 1 if "iterations" in s2 else None
        fig["nodes"] = ex.get("trace", {}).get("nodes")
        es, esl = ex.get("edge_stats"), ex.get("edge_stats_level_set")
        if es and esl:
            fig["within"] = (es["within_10pct"], es["course"]["within_10pct"],
                             es["wale"]["within_10pct"])
            fig["within_ls"] = (esl["within_10pct"], esl["course"]["within_10pct"],
                                esl["wale"]["within_10pct"])
        fig["relax"] = ex.get("relax")
        fig["schedule"] = ex.get("schedule")
    if rc != 0:
        res.failures.append(f"plan: exit {rc}: {_last_line(err)}")
        return res
    graph = read_knitgraph(out / "knitgraph.txt")
    program = read_knitout(out / "program.k")
    profile = MachineProfile()
    try:
        fabric = check_program(program, profile, source=str(out / "program.k"))
        proof = prove_fidelity(graph, program, profile, fabric=fabric)
        fig["fidelity"] = f"{proof.wale_links}w/{proof.course_links}c"
    except Exception as exc:  # the sweep reports every failure and carries on
        res.failures.append(f"fidelity: {type(exc).__name__}: {exc}")
        return res
    rc, sec, _, err = cli(["dat", str(out / "program.k"), "-o", str(out / "program.dat")])
    fig["dat_rc"], fig["dat_s"] = rc, sec
    if rc != 0:
        res.failures.append(f"dat: exit {rc}: {_last_line(err)}")
        return res
    fig["dat_bytes"] = (out / "program.dat").stat().st_size
    rc, sec, _, err = cli(["dat", "--decode", str(out / "program.dat"), "-o",
                           str(out / "decoded.k")])
    fig["decode_rc"] = rc
    if rc != 0:
        res.failures.append(f"decode: exit {rc}: {_last_line(err)}")
        return res
    decoded = read_knitout(out / "decoded.k")
    same = (needle_sequences(decoded, profile) == needle_sequences(program, profile)
            and carrier_sequences(decoded, profile) == carrier_sequences(program, profile))
    fig["roundtrip"] = same
    if not same:
        res.failures.append("decode: the decoded program lost needle or carrier sequences")
    sim.fabric.unlink(missing_ok=True)
    name = f"{case.model}-{case.factor:g}.dat"
    rc, sec, stdout, err = cli(["send", str(out / "program.dat"), "--port", sim.url,
                                "--name", name, "--start"])
    fig["send_rc"], fig["send_s"] = rc, sec
    if rc != 0:
        res.failures.append(f"send: exit {rc}: {_last_line(err)}")
        return res
    # as the demo's job: the machine reports the job finished after every course of the program
    knitted = re.search(r"^knitted \S+: (\d+) courses$", stdout, re.M)
    fig["courses"] = (int(knitted.group(1)) if knitted else None,
                      course_count(split_passes(program)))
    if fig["courses"][0] != fig["courses"][1]:
        res.failures.append(f"send: knitted {fig['courses'][0]} courses, the program has "
                            f"{fig['courses'][1]} ({_last_line(stdout)})")
    if not sim.fabric.is_file():
        res.failures.append("send: the simulator wrote no fabric")
        return res
    doc = json.loads(sim.fabric.read_text())
    fig["sim"] = (doc["passes"], doc["transfers"], doc["max_abs_rack"], len(doc["loops"]))
    fig["bed"] = (fabric.passes, fabric.transfers, fabric.max_abs_rack, len(fabric.loops))
    match = fabric_key(doc["loops"], doc["drops"]) == fabric_key(fabric.loops, fabric.drops)
    fig["fabric_match"] = match
    if not match:
        res.failures.append(f"knit: simulated fabric differs from program.k's "
                            f"(sim {fig['sim']}, bed {fig['bed']})")
    return res


def compare_no_relax(case: Case, relaxed_dir: Path, out: Path) -> str:
    """Plan ``case`` with ``--no-relax``: is program.k the same as with the relaxed positions?"""
    rc, sec, _, err = cli(case.plan_argv(out, relax=False))
    if rc != 0:
        return f"no-relax plan: exit {rc}: {_last_line(err)}"
    a, b = (relaxed_dir / "program.k").read_bytes(), (out / "program.k").read_bytes()
    ga, gb = read_knitgraph(relaxed_dir / "knitgraph.txt"), read_knitgraph(out / "knitgraph.txt")
    topo = all(np.array_equal(getattr(ga, k), getattr(gb, k))
               for k in ("row_in", "row_out", "col_in", "col_out"))
    moved = float(np.abs(ga.positions - gb.positions).max()) if ga.n == gb.n else float("nan")
    verdict = "program.k byte-identical" if a == b else "program.k DIFFERS"
    return (f"{verdict}; graph topology {'equal' if topo else 'DIFFERS'}; positions differ by "
            f"up to {moved:.3g} mm ({sec:.1f} s)")


def _fmt(o: Outcome) -> str:
    f, c = o.figures, o.case

    def pct(t):
        return "/".join(f"{100 * x:.0f}" for x in t) if t else "-"

    sch = f.get("schedule") or {}
    rel = f.get("relax") or {}
    hel = f.get("helices")
    return (f"{c.model:15} {c.factor:4g} {c.period:7.4g} {f.get('plan_rc', '-'):>3} "
            f"{f.get('plan_s', 0):6.1f} {f.get('nodes') or '-':>6} "
            f"{(f'{hel[0]}->{hel[1]}' if hel else '-'):>7} {pct(f.get('within')):>11} "
            f"{pct(f.get('within_ls')):>11} "
            f"{rel.get('max_slide_P', float('nan')):5.2f} {rel.get('rows_moved', '-'):>4} "
            f"{sch.get('passes', '-'):>6} {sch.get('transfers', '-'):>6} "
            f"{sch.get('max_rack', '-'):>4} {f.get('fidelity', '-'):>11} "
            f"{f.get('dat_rc', '-'):>3} {str(f.get('roundtrip', '-')):>5} "
            f"{f.get('send_rc', '-'):>3} {(f.get('courses') or ('-',))[0]:>5} "
            f"{str(f.get('fabric_match', '-')):>5}")


HEAD = (f"{'model':15} {'F':>4} {'P':>7} {'rc':>3} {'sec':>6} {'nodes':>6} {'helix':>7} "
        f"{'<10% a/c/w':>11} {'lvlset':>11} {'slide':>5} {'rmov':>4} {'passes':>6} "
        f"{'xfers':>6} {'rack':>4} {'fidelity':>11} {'dat':>3} {'rtrip':>5} {'snd':>3} "
        f"{'crs':>5} {'fab=':>5}")


def sweep(factors: list[float], names: set[str] | None, workdir: Path,
          no_relax: list[str]) -> list[Outcome]:
    print(HEAD)
    print("-" * len(HEAD), flush=True)
    outcomes = []
    sim = Simulator(workdir)
    try:
        for case in cases(factors, names):
            out = workdir / f"{case.model}-F{case.factor:g}"
            o = run_case(case, out, sim)
            outcomes.append(o)
            print(_fmt(o), flush=True)
    finally:
        sim_rc = sim.close()
    print(f"knit-sim at {sim.url} exited {sim_rc}")
    for o in outcomes:
        for msg in o.failures:
            print(f"FAIL {o.case.model} F={o.case.factor:g}: {msg}")
    for o in outcomes:
        if o.case.model in no_relax and o.case.factor == factors[0] and "plan_rc" in o.figures \
                and o.figures["plan_rc"] == 0:
            out = workdir / f"{o.case.model}-F{o.case.factor:g}-norelax"
            msg = compare_no_relax(o.case, workdir / f"{o.case.model}-F{o.case.factor:g}", out)
            print(f"--no-relax {o.case.model} F={o.case.factor:g}: {msg}", flush=True)
    return outcomes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5],
                    help="periods as multiples of the median edge length (default 1 0.5)")
    ap.add_argument("--only", nargs="*", help="model names to run (default: all MODELS)")
    ap.add_argument("--no-relax", nargs="*", default=["sock", "cactus"], metavar="MODEL",
                    help="also plan these at the first factor with --no-relax and compare")
    ap.add_argument("--workdir", type=Path, help="keep the outputs here (default: temporary)")
    args = ap.parse_args()
    names = set(args.only) if args.only else None
    if args.workdir:
        args.workdir.mkdir(parents=True, exist_ok=True)
        outcomes = sweep(args.factors, names, args.workdir, args.no_relax)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            outcomes = sweep(args.factors, names, Path(tmp), args.no_relax)
    sys.exit(0 if all(o.ok for o in outcomes) else 1)


if __name__ == "__main__":
    main()
