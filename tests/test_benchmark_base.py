"""``benchmarks.base``: a benchmark of this checkout runs on another ref's product code."""

from __future__ import annotations

import subprocess
import textwrap
from pathlib import Path

import pytest

from benchmarks.base import BaseRunError, print_side_by_side, run_at_ref


def _git(root: Path, *args: str) -> None:
    subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True)


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """A repository whose committed ``planner`` says "old" and whose working tree says "new",
    with a benchmark (uncommitted, as a new benchmark is) that prints what it imported."""
    (tmp_path / "planner").mkdir()
    (tmp_path / "planner" / "__init__.py").write_text('VERSION = "old"\n')
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@e", "commit", "-qm", "old")
    (tmp_path / "planner" / "__init__.py").write_text('VERSION = "new"\n')
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "__init__.py").write_text("")
    (tmp_path / "benchmarks" / "probe.py").write_text(textwrap.dedent("""\
        import json, sys
        import planner
        assert sys.argv[1] == "--json"
        print(json.dumps([{"n": int(sys.argv[2]), "version": planner.VERSION}]))
    """))
    return tmp_path


def test_the_current_benchmark_runs_on_the_base_product_code(repo: Path) -> None:
    rows = run_at_ref("HEAD", "probe", ["7"], root=repo)
    assert rows == [{"n": 7, "version": "old"}]


def test_a_module_the_base_lacks_is_missing_not_taken_from_this_checkout(repo: Path) -> None:
    """The editable install of this checkout would answer ``planner.pipeline`` (the fixture's
    base has only ``planner/__init__.py``); at the base it must be missing."""
    import importlib.util

    assert importlib.util.find_spec("planner.pipeline") is not None  # here it exists
    (repo / "benchmarks" / "probe.py").write_text(textwrap.dedent("""\
        import json
        try:
            import planner.pipeline
            found = planner.pipeline.__file__
        except ImportError as exc:
            found = type(exc).__name__
        print(json.dumps([{"pipeline": found}]))
    """))
    assert run_at_ref("HEAD", "probe", root=repo) == [{"pipeline": "ModuleNotFoundError"}]


def test_a_bad_ref_is_named(repo: Path) -> None:
    with pytest.raises(BaseRunError, match="no-such-branch"):
        run_at_ref("no-such-branch", "probe", ["1"], root=repo)


def test_a_failing_benchmark_reports_its_error(repo: Path) -> None:
    (repo / "benchmarks" / "probe.py").write_text("raise SystemExit('workload missing')\n")
    with pytest.raises(BaseRunError, match="workload missing"):
        run_at_ref("HEAD", "probe", root=repo)


def test_side_by_side_gives_the_ratio(capsys) -> None:
    print_side_by_side([{"k": 1, "s": 2.0}], [{"k": 1, "s": 4.0}], key="k", columns=["s"])
    out = capsys.readouterr().out.splitlines()
    assert out[1].split() == ["1", "2", "|", "4", "|", "0.50"]
