"""Job folders are 0700 and their files 0600 whatever the umask (issue 13, item 7): the queue's
own copies, everything the planner writes, the queue database; end to end through
``knit-station queue add`` and ``knit-station worker --once`` run at umask 000."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest
from material import MESHES

from station.jobs.private import copy_private, make_private_folder, seal_folder


def mode(path) -> int:
    return stat.S_IMODE(os.lstat(path).st_mode)


def modes_under(folder) -> dict[str, int]:
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            out[os.path.relpath(p, folder)] = mode(p)
    return out


@pytest.fixture
def umask_000():
    old = os.umask(0)
    try:
        yield
    finally:
        os.umask(old)


def test_private_folder_and_copy_ignore_the_umask(tmp_path, umask_000):
    folder = make_private_folder(tmp_path / "a" / "job")
    assert mode(folder) == 0o700
    src = tmp_path / "src.obj"
    src.write_text("v 0 0 0\n")
    assert mode(src) == 0o666  # what the umask gives an ordinary write
    copy_private(src, folder / "mesh.obj")
    assert mode(folder / "mesh.obj") == 0o600
    assert (folder / "mesh.obj").read_text() == "v 0 0 0\n"


def test_copy_refuses_a_link_planted_at_the_target(tmp_path):
    outside = tmp_path / "outside.txt"
    outside.write_text("keep me")
    folder = make_private_folder(tmp_path / "job")
    (folder / "mesh.obj").symlink_to(outside)
    src = tmp_path / "src.obj"
    src.write_text("v 0 0 0\n")
    with pytest.raises(FileExistsError):
        copy_private(src, folder / "mesh.obj")
    assert outside.read_text() == "keep me"


def test_seal_makes_files_0600_and_folders_0700_and_leaves_link_targets(tmp_path, umask_000):
    folder = tmp_path / "job"
    (folder / "sub").mkdir(parents=True)
    (folder / "program.dat").write_bytes(b"x")
    (folder / "sub" / "report.json").write_text("{}")
    outside = tmp_path / "outside.txt"
    outside.write_text("x")
    (folder / "link").symlink_to(outside)
    seal_folder(folder)
    assert mode(folder) == 0o700
    assert mode(folder / "sub") == 0o700
    assert mode(folder / "program.dat") == 0o600
    assert mode(folder / "sub" / "report.json") == 0o600
    assert mode(outside) == 0o666  # not the station's file: untouched through the link


def test_queue_add_makes_a_private_job_at_umask_000(q, mesh, umask_000):
    job = q.add(mesh, name="tube")
    folder = q.folder(job)
    assert mode(folder) == 0o700 and mode(folder.parent) == 0o700
    assert modes_under(folder) == {"mesh.obj": 0o600}
    assert mode(q.path) == 0o600


@pytest.mark.integration
def test_cli_queue_add_and_worker_at_umask_000_leave_nothing_readable(tmp_path):
    """What the operator runs: two real processes started with umask 000."""
    root = tmp_path / "data"
    config = tmp_path / "config.toml"
    config.write_text(f'data_root = "{root}"\n[machine]\nsim_speed = 0\n')
    env = dict(os.environ, KNIT_STATION_CONFIG=str(config))

    def station(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "station.cli", *args], env=env,
                              capture_output=True, text=True, timeout=600,
                              preexec_fn=lambda: os.umask(0))

    added = station("queue", "add", str(MESHES / "curved-cylinder-9x6.obj"), "--name", "elbow",
                    "--course-height", "0.5", "--wale-width", "0.5")
    assert added.returncode == 0, added.stderr
    ran = station("worker", "--once", "--unattended")
    assert ran.returncode == 0, ran.stderr
    [folder] = (root / "jobs").iterdir()
    found = modes_under(folder)
    assert {"mesh.obj", "program.dat", "program.k", "knitgraph.txt", "report.json"} <= set(found)
    assert {name: m for name, m in found.items() if m != (0o700 if (folder / name).is_dir()
                                                          else 0o600)} == {}
    assert mode(folder) == 0o700 and mode(root / "jobs") == 0o700
    for name in os.listdir(root):  # the queue database and SQLite's -wal / -shm files
        if name.startswith("queue.sqlite3"):
            assert mode(root / name) == 0o600, name
