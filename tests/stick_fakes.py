"""Stand-ins for a stick that fails: injected into the stick writer's ``opener`` (unit and
worker tests; the CLI tests use real folders)."""

from __future__ import annotations

import errno
import functools
import os

from drivers.transports.usb_drive import write_to_drive


class FailingFile:
    """A real file that raises ``OSError(code)`` once more than ``limit`` bytes are written."""

    def __init__(self, path, limit: int, code: int, message: str):
        self.real = open(path, "xb")
        self.limit, self.code, self.message = limit, code, message

    def write(self, b):
        if self.real.tell() + len(b) > self.limit:
            raise OSError(self.code, self.message)
        return self.real.write(b)

    def flush(self):
        self.real.flush()

    def fileno(self):
        return self.real.fileno()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.real.close()


def quota_writer(quota: int):
    """A stick with ``quota`` bytes of room (ENOSPC beyond)."""
    return functools.partial(write_to_drive, chunk=1024, opener=lambda p: FailingFile(
        p, quota, errno.ENOSPC, "No space left on device"))


def read_only_writer():
    def opener(path):
        raise OSError(errno.EROFS, "Read-only file system", str(path))
    return functools.partial(write_to_drive, opener=opener)


def pulled_writer(after: int):
    """A stick pulled after ``after`` bytes: the write fails with EIO."""
    return functools.partial(write_to_drive, chunk=1024, opener=lambda p: FailingFile(
        p, after, errno.EIO, "Input/output error (stick pulled)"))


def listing(folder) -> list[str]:
    return sorted(os.listdir(folder))
