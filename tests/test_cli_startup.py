"""A command imports what it uses when it runs: ``--help`` and ``queue list`` load neither SciPy
nor Textual (each is checked in a fresh interpreter, the way an operator runs them), and options
given before the sub-command reach it."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from station.cli import build_parser, merge_globals

PROBE = """
import json, sys
from station.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(m.split(".")[0] for m in sys.modules)}))
"""


def _modules(args: list[str]) -> tuple[int, set[str]]:
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True,
                         timeout=60, check=False)
    last = json.loads(out.stdout.strip().splitlines()[-1])
    return last["code"], set(last["modules"])


@pytest.mark.parametrize("args", [["--help"], ["queue", "--help"], ["plan", "--help"]])
def test_help_loads_no_scipy_or_textual(args):
    code, mods = _modules(args)
    assert code == 0
    assert not mods & {"scipy", "textual", "trimesh", "numpy"}, mods & {"scipy", "textual"}


def test_queue_list_loads_no_scipy_or_textual(tmp_path):
    code, mods = _modules(["queue", "--data-root", str(tmp_path), "list"])
    assert code == 0
    assert "sqlite3" in mods  # it did read the queue
    assert not mods & {"scipy", "textual"}


def test_config_and_data_root_before_the_sub_command(tmp_path):
    p = build_parser()
    args = merge_globals(p.parse_args(["--config", "a.toml", "--data-root", "/d", "worker"]))
    assert (args.config, args.data_root) == ("a.toml", "/d")
    # the one after the sub-command wins
    args = merge_globals(p.parse_args(["--config", "a.toml", "worker", "--config", "b.toml"]))
    assert args.config == "b.toml"


def test_config_before_the_sub_command_is_read(tmp_path, capsys):
    from station.cli import main

    cfg = tmp_path / "c.toml"
    cfg.write_text(f'data_root = "{tmp_path / "root"}"\n', encoding="utf-8")
    assert main(["--config", str(cfg), "queue", "list"]) == 0
    assert str(tmp_path / "root") in capsys.readouterr().out
    cfg.write_text("no_such_key = 1\n", encoding="utf-8")
    assert main(["--config", str(cfg), "queue", "list"]) == 3
    assert "no_such_key" in capsys.readouterr().err
