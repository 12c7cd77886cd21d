"""Export a .dat to a mounted USB memory stick the way the machine reads it.

The file is written under a temporary name in the same folder, flushed and fsync'd, read back
and compared, then renamed over the final name (atomic on one file system) and the folder
fsync'd. If anything fails, the temporary file is removed and an earlier file of the same name
is left as it was: the final name never holds half a file.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from planner.errors import InputError, MachineError
from planner.progress import Progress, no_progress

TEMP_PREFIX = ".knit-partial-"


class DriveError(MachineError):
    """Writing to the USB stick failed (full, pulled, read-only, or the read-back differs)."""


def _check_name(name: str) -> None:
    if not name or "/" in name or "\\" in name or name.startswith(".") or len(name) > 255:
        raise InputError(f"file name {name!r} cannot go on the stick: use a plain name "
                         f"without path separators or a leading dot, e.g. sweater.dat")


def write_to_drive(data: bytes, folder: str | Path, name: str, *, chunk: int = 1 << 16,
                   progress: Progress = no_progress,
                   opener: Callable[[Path], BinaryIO] = lambda p: open(p, "xb")) -> Path:
    """Write ``data`` as ``folder/name``; returns the final path. ``opener`` is injectable so a
    test can simulate a stick pulled mid-write."""
    _check_name(name)
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a mounted folder; mount the stick and pass its "
                         f"folder (e.g. /media/usb)")
    final = folder / name
    temp = folder / f"{TEMP_PREFIX}{os.getpid()}-{name}"
    try:
        with opener(temp) as fh:
            for pos in range(0, len(data), chunk):
                fh.write(data[pos:pos + chunk])
                progress("usb-drive", min(1.0, (pos + chunk) / max(len(data), 1)),
                         f"{min(pos + chunk, len(data))} of {len(data)} bytes")
            fh.flush()
            os.fsync(fh.fileno())
        back = temp.read_bytes()
        if back != data:
            raise DriveError(f"{final}: read back {len(back)} bytes that differ from the "
                             f"{len(data)} written; nothing was left under that name, the "
                             f"stick may be failing, try another")
        os.replace(temp, final)
        _fsync_dir(folder)
    except OSError as exc:
        _remove(temp)
        raise DriveError(f"writing {final} failed: {exc}; nothing was left under that name, "
                         f"check the stick is inserted, writable and has room") from exc
    except BaseException:
        _remove(temp)
        raise
    return final


def stale_temporaries(folder: str | Path) -> list[Path]:
    """Temporary files left by a writer that was killed (safe to delete)."""
    return sorted(Path(folder).glob(TEMP_PREFIX + "*"))


def _remove(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return  # some platforms / file systems cannot open a folder; the rename still happened
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
