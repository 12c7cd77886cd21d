"""USB-stick export: atomic write, read-back, interrupted writes leave no half file."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time

import pytest

from drivers.transports.usb_drive import DriveError, stale_temporaries, write_to_drive
from planner.errors import InputError


def test_write_lands_under_the_final_name_with_the_same_bytes(tmp_path):
    data = os.urandom(300_000)
    seen = []
    path = write_to_drive(data, tmp_path, "sweater.dat", progress=lambda *a: seen.append(a))
    assert path == tmp_path / "sweater.dat" and path.read_bytes() == data
    assert seen[-1][1] == 1.0 and stale_temporaries(tmp_path) == []


class _PulledStick(io.BytesIO):
    def __init__(self, path, after):
        super().__init__()
        self.path, self.after = path, after
        self.real = open(path, "xb")

    def write(self, b):
        if self.real.tell() + len(b) > self.after:
            raise OSError(5, "Input/output error (stick pulled)")
        return self.real.write(b)

    def fileno(self):
        return self.real.fileno()

    def close(self):
        self.real.close()


def test_interrupted_write_leaves_no_half_file_and_keeps_the_old_one(tmp_path):
    old = b"previous version"
    (tmp_path / "sweater.dat").write_bytes(old)
    with pytest.raises(DriveError, match="nothing was left under that name"):
        write_to_drive(os.urandom(200_000), tmp_path, "sweater.dat", chunk=4096,
                       opener=lambda p: _PulledStick(p, after=50_000))
    assert (tmp_path / "sweater.dat").read_bytes() == old
    assert stale_temporaries(tmp_path) == []
    with pytest.raises(DriveError):
        write_to_drive(os.urandom(10_000), tmp_path, "new.dat", chunk=1000,
                       opener=lambda p: _PulledStick(p, after=5_000))
    assert not (tmp_path / "new.dat").exists()


def test_killed_writer_leaves_no_file_under_the_final_name(tmp_path):
    code = (
        "import sys, time\n"
        "from drivers.transports.usb_drive import write_to_drive\n"
        "write_to_drive(b'x' * 10_000_000, sys.argv[1], 'big.dat', chunk=10_000,\n"
        "               progress=lambda *a: time.sleep(0.001))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)],
                            cwd=os.path.dirname(os.path.dirname(__file__)))
    deadline = time.monotonic() + 20
    while not stale_temporaries(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)
    proc.kill()
    proc.wait()
    assert stale_temporaries(tmp_path), "the writer never started"
    assert not (tmp_path / "big.dat").exists()


def test_bad_name_and_missing_folder_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="path separators"):
        write_to_drive(b"x", tmp_path, "../evil.dat")
    with pytest.raises(InputError, match="not a mounted folder"):
        write_to_drive(b"x", tmp_path / "nope", "a.dat")


class _LyingStick(io.BytesIO):
    """Accepts the writes but stores damaged bytes (a failing flash chip)."""

    def __init__(self, path):
        super().__init__()
        self.real = open(path, "xb")

    def write(self, b):
        return self.real.write(bytes(x ^ 1 for x in b[:10]) + b[10:])

    def fileno(self):
        return self.real.fileno()

    def close(self):
        self.real.close()


def test_read_back_that_differs_is_an_error(tmp_path):
    with pytest.raises(DriveError, match="differ"):
        write_to_drive(os.urandom(5000), tmp_path, "a.dat", opener=_LyingStick)
    assert not (tmp_path / "a.dat").exists() and stale_temporaries(tmp_path) == []
