"""The simulator's store never follows links (issue 13, item 7): a link planted at
``.NAME.part`` or at ``NAME`` cannot make an upload write outside the store; the store's
temporary files are its own (random name, ``O_EXCL``), and stored files are 0600. Unit cases on
``FileStore`` and one end to end: a ``knit-sim --store`` process and ``knit-station send``."""

from __future__ import annotations

import hashlib
import os
import stat
import subprocess
import sys

import pytest

from simulators import filestore
from simulators.filestore import FileStore, StoreError, StoreFolderError
from simulators.samples import tube_program


def commit(store: FileStore, name: str, data: bytes) -> None:
    digest = hashlib.sha256(data).hexdigest()
    store.begin(name, len(data), digest)
    store.write(name, 0, data)
    store.commit(name, digest)


@pytest.fixture
def outside(tmp_path):
    p = tmp_path / "outside.txt"
    p.write_bytes(b"not the store's file")
    return p


@pytest.mark.parametrize("planted", [".program.dat.part", "program.dat"])
def test_a_planted_link_is_never_written_through(tmp_path, outside, planted):
    """At the old fixed temporary name it used to be followed (an upload could overwrite any
    file the simulator's user may write); at the name itself the link is replaced."""
    root = tmp_path / "store"
    root.mkdir()
    (root / planted).symlink_to(outside)
    commit(FileStore(1 << 20, root), "program.dat", b"DATA")
    assert outside.read_bytes() == b"not the store's file"
    assert not (root / "program.dat").is_symlink()
    assert (root / "program.dat").read_bytes() == b"DATA"
    assert stat.S_IMODE(os.stat(root / "program.dat").st_mode) == 0o600


def test_a_planted_temporary_name_is_skipped_for_a_fresh_one(tmp_path, outside, monkeypatch):
    root = tmp_path / "store"
    root.mkdir()
    (root / ".a.dat.guessed.part").symlink_to(outside)
    tokens = iter(["guessed", "fresh"])
    monkeypatch.setattr(filestore.secrets, "token_hex", lambda n: next(tokens))
    commit(FileStore(1 << 20, root), "a.dat", b"DATA")
    assert outside.read_bytes() == b"not the store's file"
    assert (root / "a.dat").read_bytes() == b"DATA"
    assert sorted(p.name for p in root.iterdir()) == [".a.dat.guessed.part", "a.dat"]


def test_when_every_temporary_name_is_taken_nothing_planted_is_removed(tmp_path, outside,
                                                                       monkeypatch):
    root = tmp_path / "store"
    root.mkdir()
    (root / ".a.dat.taken.part").symlink_to(outside)
    monkeypatch.setattr(filestore.secrets, "token_hex", lambda n: "taken")
    with pytest.raises(StoreError, match="no free temporary name"):
        commit(FileStore(1 << 20, root), "a.dat", b"DATA")
    assert (root / ".a.dat.taken.part").is_symlink()  # not ours: left for the operator to see
    assert outside.read_bytes() == b"not the store's file"


def test_a_store_that_cannot_be_written_is_a_store_error(tmp_path):
    root = tmp_path / "store"
    root.mkdir()
    (root / "a.dat").mkdir()  # a folder where the file should go
    store = FileStore(1 << 20, root)
    with pytest.raises(StoreError, match=r"a\.dat: cannot write it into the store") as err:
        commit(store, "a.dat", b"DATA")
    assert err.value.exit_code == 4
    assert [p.name for p in root.iterdir()] == ["a.dat"]  # no temporary file left behind


def test_a_store_folder_that_is_a_link_is_refused(tmp_path, outside):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "store").symlink_to(real)
    with pytest.raises(StoreFolderError, match="is a symbolic link") as err:
        FileStore(1 << 20, tmp_path / "store")
    assert err.value.exit_code == 3 and "\n" not in str(err.value)
    with pytest.raises(StoreFolderError, match="is not a folder"):
        FileStore(1 << 20, outside)


def test_a_link_swapped_in_for_the_store_folder_later_is_not_followed(tmp_path, outside):
    root = tmp_path / "store"
    root.mkdir()
    store = FileStore(1 << 20, root)
    root.rmdir()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    root.symlink_to(elsewhere)
    with pytest.raises(StoreError, match="cannot open the store"):
        commit(store, "a.dat", b"DATA")
    assert list(elsewhere.iterdir()) == []


@pytest.mark.integration
def test_send_to_a_knit_sim_process_does_not_follow_a_planted_link(tmp_path, outside):
    from test_sim_cli import launch, stop

    root = tmp_path / "store"
    root.mkdir()
    (root / ".tube.k.part").symlink_to(outside)
    (root / "tube.k").symlink_to(outside)
    program = tmp_path / "tube.k"
    program.write_text(tube_program(3, 3))
    proc, url = launch("--tcp", "127.0.0.1:0", "--store", str(root), "--speed", "0")
    try:
        sent = subprocess.run([sys.executable, "-m", "station.cli", "send", str(program),
                               "--port", url], capture_output=True, text=True, timeout=120)
        assert sent.returncode == 0, sent.stderr
    finally:
        assert stop(proc) == 0
    assert outside.read_bytes() == b"not the store's file"
    assert (root / "tube.k").read_bytes() == program.read_bytes()
    assert not (root / "tube.k").is_symlink()
