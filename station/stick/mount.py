"""Is a folder a mounted stick we can write to, and how much room it has.

Writing to ``/media/usb`` while no stick is mounted there would quietly fill the station's own
disk, and the operator would carry an empty stick to the machine; so a drive folder must be a
mount point or lie inside one (other than ``/``). ``require_mount=False`` (``--any-folder``,
``folder://DIR``) accepts any folder, for a network share the machine reads, or a test.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from planner.errors import InputError


class StickMissingError(InputError):
    """The drive folder does not exist, is not a folder, or no stick is mounted there."""


def mount_point(folder: Path) -> Path | None:
    """The mount point ``folder`` lies in, or None if that is only the root file system."""
    here = folder.resolve()
    while here != here.parent:
        if os.path.ismount(here):
            return here
        here = here.parent
    return None


def mount_problem(folder: Path, *, require_mount: bool = True) -> str | None:
    """Why ``folder`` cannot take a program (missing, not a folder, not mounted), or None."""
    if not folder.exists():
        return f"{folder} does not exist; insert the stick and give the folder it is mounted at"
    if not folder.is_dir():
        return f"{folder} is not a folder; give the folder the stick is mounted at"
    if require_mount and mount_point(folder) is None:
        return (f"{folder} is not on a mounted drive (it is on the station's own disk); "
                "mount the stick there, or pass --any-folder for a plain folder")
    return None


def check_drive(folder: Path, *, require_mount: bool = True) -> None:
    problem = mount_problem(folder, require_mount=require_mount)
    if problem is not None:
        raise StickMissingError(problem)


def read_only(folder: Path) -> bool:
    """True when the file system is mounted read-only (or the write-protect tab is set)."""
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def room(folder: Path) -> tuple[int, int] | None:
    """(free, total) bytes on the stick, or None when it cannot be asked."""
    try:
        usage = shutil.disk_usage(folder)
    except OSError:
        return None
    return usage.free, usage.total
