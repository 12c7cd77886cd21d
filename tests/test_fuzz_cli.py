"""The commands an operator runs on a damaged file end with exit 0 or 3 and at most one error
line, never a traceback: the readers (fuzzed directly in test_fuzz_readers.py) and the
command's own code after them (printing loops, stats, listings, scheduling a graph the reader
accepted). In-process ``main`` with the
real argument parsing; a few cases per command by default, 200 in the slow campaign."""

from __future__ import annotations

import contextlib
import io

import pytest
from fuzz_targets import targets, workdir
from hypothesis import HealthCheck, given, settings

from station.cli import main

#: command line (FILE is the damaged file) and the reader whose seeds and damage it gets
COMMANDS = {
    "mesh": (["mesh", "FILE.obj", "--json"], "mesh .obj"),
    "mesh ply": (["mesh", "FILE.ply"], "mesh .ply"),
    "check": (["check", "FILE.txt"], "knit graph"),
    "schedule": (["schedule", "FILE.txt", "--out", "OUT.k"], "knit graph"),
    "dat encode": (["dat", "FILE.k", "-o", "OUT.dat"], "knitout"),
    "dat decode": (["dat", "--decode", "FILE.dat", "-o", "OUT.k"], ".dat"),
    "dat dump": (["dat", "--dump", "FILE.dat", "-o", "OUT.txt"], ".dat"),
}
TARGETS = {t.name: t for t in targets()}
_SETTINGS = dict(deadline=None, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def run_command(argv: list[str], data: bytes) -> tuple[int, str]:
    folder = workdir()
    args = []
    for a in argv:
        if a.startswith("FILE"):
            path = folder / ("cli-case" + a[4:])
            path.write_bytes(data)
            a = str(path)
        elif a.startswith("OUT"):
            a = str(folder / ("cli-out" + a[3:]))
        args.append(a)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(args)
    return code, err.getvalue()


def _campaign(name: str, examples: int) -> None:
    argv, reader = COMMANDS[name]

    @settings(max_examples=examples, **_SETTINGS)
    @given(data=TARGETS[reader].cases())
    def one(data):
        code, err = run_command(argv, data)
        assert code in (0, 3), (code, err)
        errors = [line for line in err.splitlines() if line.startswith("knit-station: error:")]
        assert len(errors) == (code == 3), err
        assert "Traceback" not in err

    one()


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_command_on_damaged_files(name):
    _campaign(name, 8)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_command_campaign(name):
    _campaign(name, 200)
