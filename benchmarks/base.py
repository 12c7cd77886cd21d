"""Run a benchmark of this checkout against the product code of another git ref, side by side.

A ``--base REF`` option of a benchmark asks: "what did the previous main do on the same
workload, measured in the same run?". The base's own benchmark script may not exist yet (the
benchmark is often new with the change it measures), so the *current* ``benchmarks/`` folder
is laid over an export of REF (``git archive``, no worktree left behind) and run there with
``--json``: the workload and the measuring code are this checkout's, the planner, drivers and
station are REF's. A benchmark used this way must therefore cope with the base's older API
(``try``/``except ImportError`` or ``TypeError`` around what is new) and print its rows as one
JSON array on stdout (progress goes to stderr).

    from benchmarks.base import run_at_ref, print_side_by_side
    base_rows = run_at_ref("main", "solve_s1_scale", ["--repeat", "3"])
    print_side_by_side(rows, base_rows, key="integers", columns=["seconds", "proven"])
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class BaseRunError(RuntimeError):
    """The benchmark could not be run at the base ref (bad ref, or the run failed)."""


def export_ref(ref: str, into: Path, root: Path = ROOT) -> Path:
    """Write the tree of ``ref`` (a branch, tag or commit of the repository at ``root``) into
    ``into``."""
    try:
        archive = subprocess.run(["git", "-C", str(root), "archive", "--format=tar", ref],
                                 check=True, capture_output=True).stdout
    except subprocess.CalledProcessError as exc:
        raise BaseRunError(f"cannot export git ref {ref!r}: {exc.stderr.decode().strip()} "
                           "(give a branch, tag or commit of this repository)") from exc
    tar_path = into / "base.tar"
    tar_path.write_bytes(archive)
    tree = into / "tree"
    tree.mkdir()
    with tarfile.open(tar_path) as tar:
        tar.extractall(tree, filter="data")
    tar_path.unlink()
    return tree


def run_at_ref(ref: str, module_name: str, args: Sequence[str] = (),
               timeout_s: float | None = None, root: Path = ROOT) -> list[dict]:
    """Run ``benchmarks.<module_name> --json ARGS`` of this checkout on REF's product code.

    Returns the rows the benchmark printed (a JSON array on stdout). The interpreter is this
    one (same installed dependencies); ``sys.path`` starts at the exported tree, and
    ``benchmarks/confine.py`` takes ``planner``/``drivers``/``simulators``/``station`` from that
    tree alone: a module REF lacks is missing there (``ImportError``), not filled in from this
    checkout by its editable install.
    """
    with tempfile.TemporaryDirectory(prefix="knit-bench-base-") as tmp:
        tree = export_ref(ref, Path(tmp), root)
        shutil.rmtree(tree / "benchmarks", ignore_errors=True)
        shutil.copytree(root / "benchmarks", tree / "benchmarks",
                        ignore=shutil.ignore_patterns("__pycache__"))
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(tree)] + [p for p in
                                             env.get("PYTHONPATH", "").split(os.pathsep) if p])
        env["KNIT_BENCH_BASE_REF"] = ref  # a benchmark may say which side it is
        env["KNIT_BENCH_ROOT"] = str(root)  # and measure with this checkout's own code
        # confine.py: the base's product modules only, none filled in from this checkout
        cmd = [sys.executable, str(Path(__file__).with_name("confine.py")), str(tree),
               f"benchmarks.{module_name}", "--json", *args]
        done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True,
                              timeout=timeout_s)
        if done.returncode != 0:
            tail = "\n".join(done.stderr.strip().splitlines()[-15:])
            raise BaseRunError(f"benchmarks.{module_name} failed at {ref!r} "
                               f"(exit {done.returncode}):\n{tail}")
        try:
            rows = json.loads(done.stdout)
        except json.JSONDecodeError as exc:
            raise BaseRunError(f"benchmarks.{module_name} at {ref!r} printed no JSON array on "
                               f"stdout ({exc}); its --json mode must print only the rows") from exc
    if not isinstance(rows, list):
        raise BaseRunError(f"benchmarks.{module_name} at {ref!r} printed {type(rows).__name__}, "
                           "not a JSON array of rows")
    return rows


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    return "-" if value is None else str(value)


def print_side_by_side(rows: Sequence[dict], base_rows: Sequence[dict], key: str,
                       columns: Sequence[str], base_label: str = "base",
                       file=None) -> None:
    """One line per ``key`` value: each column now | at the base, and now/base for numbers."""
    file = sys.stdout if file is None else file
    base_by_key = {r.get(key): r for r in base_rows}
    head = [key] + [f"{c} (now | {base_label} | ratio)" for c in columns]
    print("  ".join(head), file=file)
    for row in rows:
        old = base_by_key.get(row.get(key), {})
        cells = [_cell(row.get(key))]
        for c in columns:
            new_v, old_v = row.get(c), old.get(c)
            ratio = "-"
            if (isinstance(new_v, (int, float)) and isinstance(old_v, (int, float))
                    and not isinstance(new_v, bool) and old_v):
                ratio = f"{new_v / old_v:.2f}"
            cells.append(f"{_cell(new_v)} | {_cell(old_v)} | {ratio}")
        print("  ".join(cells), file=file)
