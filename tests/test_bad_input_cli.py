"""The known bad inputs of issue 13 through what the operator runs: each exits 3 with one line
on stderr and no traceback, and a job with a damaged constraints file fails with that reason in
the worker (it used to fail with an internal error)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from material import KNITGRAPHS, MESHES

from station import exit_codes
from station.cli import main

HUGE = str(2**63)


def station(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "station.cli", *args], capture_output=True,
                          text=True, timeout=600, env=env)


def one_line_error(stderr: str) -> str:
    """The one error line (the last line; progress lines of a stage may come before it)."""
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert [s for s in lines if "error" in s] == lines[-1:]
    assert lines[-1].startswith("knit-station: error: ")
    return lines[-1]


@pytest.fixture
def huge_mesh(tmp_path):
    lines = (MESHES / "curved-cylinder-9x6.obj").read_text().splitlines()
    first = next(i for i, s in enumerate(lines) if s.startswith("v "))
    lines[first] = "v 1e308 0 0"
    p = tmp_path / "huge.obj"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.integration
def test_mesh_with_a_coordinate_of_1e308_is_one_line_exit_3(huge_mesh):
    done = station("mesh", str(huge_mesh))
    assert done.returncode == exit_codes.BAD_INPUT
    line = one_line_error(done.stderr)
    assert f"{huge_mesh}: coordinates beyond ±1e+09 mesh units at vertex 0" in line


def test_knit_graph_with_an_id_past_int64_names_the_line(tmp_path, capsys):
    lines = (KNITGRAPHS / "sock-cut.txt").read_text().splitlines()
    words = lines[3].split()
    words[5] = HUGE  # row_out of the fourth line
    lines[3] = " ".join(words)
    p = tmp_path / "graph.txt"
    p.write_text("\n".join(lines) + "\n")
    assert main(["check", str(p)]) == exit_codes.BAD_INPUT
    line = one_line_error(capsys.readouterr().err)
    assert f"{p}:4: row_out = {HUGE} is out of range" in line


def test_constraints_not_utf8_is_one_line_exit_3(tmp_path, capsys):
    bad = tmp_path / "c.toml"
    bad.write_bytes(b"[options]\nroot_loop = 0 # \xe9t\xe9\n")
    assert main(["plan", str(MESHES / "cylinder-27x10.obj"), "--start", "0", "--end", "1",
                 "--course-height", "4", "--wale-width", "4", "--constraints", str(bad),
                 "--out", str(tmp_path / "out")]) == 3
    line = one_line_error(capsys.readouterr().err)
    assert f"{bad}: cannot read the constraints file: not UTF-8 text (byte 26)" in line


@pytest.mark.parametrize("args", [
    ["add", "MESH", "--priority", HUGE],
    ["add", "MESH", "--copies", HUGE],
    ["priority", "1", HUGE],
    ["copies", "1", HUGE],
    ["show", HUGE],
    ["cancel", "-" + HUGE + "0"],
    ["retry", "1", "--from-course", HUGE],
])
def test_queue_integers_past_int64_are_one_line_exit_3(tmp_path, mesh, capsys, args):
    root = str(tmp_path / "data")
    assert main(["queue", "--data-root", root, "add", str(mesh)]) == 0
    capsys.readouterr()
    args = [str(mesh) if a == "MESH" else a for a in args]
    assert main(["queue", "--data-root", root, *args]) == exit_codes.BAD_INPUT
    line = one_line_error(capsys.readouterr().err)
    assert "is outside" in line or "no job" in line
    assert main(["queue", "--data-root", root, "list", "--json"]) == 0
    [job] = json.loads(capsys.readouterr().out)["jobs"]  # nothing was added or changed
    assert (job["priority"], job["copies"], job["state"]) == (0, 1, "queued")


@pytest.mark.integration
def test_worker_fails_a_job_whose_constraints_are_not_utf8_with_that_reason(tmp_path):
    root = tmp_path / "data"
    config = tmp_path / "config.toml"
    config.write_text(f'data_root = "{root}"\n[machine]\nsim_speed = 0\n')
    env = {**os.environ, "KNIT_STATION_CONFIG": str(config)}
    bad = tmp_path / "c.toml"
    bad.write_bytes(b"\xff\xfe[options]\n")
    added = station("queue", "add", str(MESHES / "curved-cylinder-9x6.obj"), "--constraints",
                    str(bad), env=env)
    assert added.returncode == 0, added.stderr
    ran = station("worker", "--once", "--unattended", env=env)
    assert ran.returncode == exit_codes.FAILURE and "Traceback" not in ran.stderr
    shown = station("queue", "list", "--json", env=env)
    [job] = json.loads(shown.stdout)["jobs"]
    assert job["state"] == "failed"
    assert "cannot read the constraints file: not UTF-8 text (byte 0)" in job["reason"]
    assert "internal error" not in job["reason"]


@pytest.mark.integration
def test_queue_priority_past_int64_in_a_child_process(tmp_path):
    root = str(tmp_path / "data")
    mesh = tmp_path / "t.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert station("queue", "--data-root", root, "add", str(mesh)).returncode == 0
    done = station("queue", "--data-root", root, "priority", "1", HUGE)
    assert done.returncode == exit_codes.BAD_INPUT
    assert one_line_error(done.stderr) == (f"knit-station: error: priority = {HUGE} is outside "
                                           "-1000000..1000000; higher runs first")


@pytest.mark.integration
def test_knit_sim_process_survives_garbage_on_its_tcp_port_then_knits(tmp_path):
    """Damaged frames, random bytes and a frame with a good CRC but a nonsense payload, from a
    raw TCP client; the simulator process stays up and the next real ``send`` works."""
    import random
    import socket

    from test_sim_cli import launch, stop

    from drivers.link.control import Control
    from drivers.link.frame import Frame, encode_frame
    from simulators.samples import tube_program

    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(tmp_path / "store"), "--speed",
                       "0")
    try:
        host, port = url.removeprefix("socket://").rsplit(":", 1)
        rnd = random.Random(13)
        good = encode_frame(Frame(0x20, 0, 0, b"\x00\x05hello" + bytes(40), epoch=1))
        junk = [bytes(rnd.randrange(256) for _ in range(4096)), good[:-3] + b"\xc0",
                encode_frame(Frame(Control.SYNC, 0, 0, b"\x01")),
                encode_frame(Frame(Control.SYNC, 0, 0, bytes(21) + b"\x07")), good * 3]
        with socket.create_connection((host, int(port)), timeout=5) as raw:
            for piece in junk:
                raw.sendall(piece)
        program = tmp_path / "tube.k"
        program.write_text(tube_program(3, 3))
        sent = station("send", str(program), "--port", url)
        assert sent.returncode == 0, sent.stderr
        assert proc.poll() is None
    finally:
        assert stop(proc) == 0
    assert (tmp_path / "store" / "tube.k").read_bytes() == program.read_bytes()
