"""``export_program``: put one checked program on the stick, listed in its manifest.

Order, cheapest refusal first, so a refusal writes nothing: the name (``names``), the folder
(``mount``), the program (``verify``), a clash with a file already on the stick (the same
content, or the same job from this station, is replaced; anything else needs ``replace``),
then room for the program and the manifest. The program goes through the stick writer
(``drivers.transports.usb_drive.write_to_drive``: temporary name, fsync, read-back, atomic
rename, folder fsync), then the manifest the same way, so when it returns the stick can be
pulled. The writer is injectable: tests give it a quota, a read-only or a pulled stick.
"""

from __future__ import annotations

import errno
import hashlib
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from drivers.transports.usb_drive import TEMP_PREFIX, DriveError, write_to_drive
from planner.errors import InputError
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress
from station.stick.manifest import (
    MANIFEST,
    StickEntry,
    entry_for,
    manifest_bytes,
    read_manifest,
    with_entry,
)
from station.stick.mount import StickMissingError, check_drive, read_only, room
from station.stick.names import check_stick_name, clash
from station.stick.verify import verify_dat

Writer = Callable[..., Path]  # write_to_drive(data, folder, name, *, progress) -> final path
#: Room kept free beyond the program and the manifest (FAT clusters, directory entries).
SLACK = 64 * 1024


class StickNameClash(InputError):
    """Another file of that name is on the stick (give another --name, or --replace)."""


class StickFullError(DriveError):
    """The program does not fit on the stick."""


class StickReadOnlyError(DriveError):
    """The stick is mounted read-only or write-protected."""


@dataclass(frozen=True)
class ExportRecord:
    path: Path
    entry: StickEntry
    replaced: str = ""  # the name of the file it replaced ("" = a new file)


def utc_stamp(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def export_program(data: bytes, folder: Path, name: str, *, profile: MachineProfile,
                   source: str, job: int | None = None, job_name: str = "",
                   station: str = "", replace: bool = False, require_mount: bool = True,
                   writer: Writer = write_to_drive, progress: Progress = no_progress,
                   clock: Callable[[], float] = time.time) -> ExportRecord:
    """Write ``data`` as ``folder/name``; raises before writing anything when it cannot."""
    folder = Path(folder)
    name = check_stick_name(name)
    check_drive(folder, require_mount=require_mount)
    progress("verify", 0.0, f"checking {source}")
    facts = verify_dat(data, profile, source=source, progress=progress)
    progress("verify", 1.0, f"{facts.courses} courses, yarns {' '.join(facts.yarns) or '-'}")
    digest = hashlib.sha256(data).hexdigest()
    entries = read_manifest(folder)
    existing = clash(folder, name)
    if existing is not None and not replace:
        listed = entry_for(entries, existing.name)
        ours = listed is not None and job is not None and listed.job == job \
            and listed.station == station
        if not ours and _sha256(existing) != digest:
            what = (f"job {listed.job} {listed.job_name}, written {listed.written}"
                    if listed is not None and listed.job is not None else "not ours")
            raise StickNameClash(f"{existing}: the stick already has a different file of that "
                                 f"name ({what}); give another --name or pass --replace")
    entry = StickEntry(name=name, sha256=digest, size=len(data), courses=facts.courses,
                       yarns=facts.yarns, written=utc_stamp(clock()), job=job,
                       job_name=job_name, station=station)
    try:
        manifest = manifest_bytes(with_entry(entries, entry, folder))
        _check_room(folder, len(data) + len(manifest))
        _remove_dead_temporaries(folder)
        path = _write(writer, data, folder, name, progress)
        if existing is not None and existing.name != name:  # a case-sensitive stick: one copy
            existing.unlink(missing_ok=True)
        _write(writer, manifest, folder, MANIFEST, no_progress)
    except OSError as exc:  # listing or tidying the stick, outside the writer's own care
        if not folder.is_dir():
            raise StickMissingError(f"{folder}: the stick went away ({exc.strerror}); "
                                    "insert it again and export again") from None
        raise DriveError(f"{folder}: the stick failed ({exc}); check it and export "
                         "again") from exc
    return ExportRecord(path=path, entry=entry,
                        replaced=existing.name if existing is not None else "")


def _write(writer: Writer, data: bytes, folder: Path, name: str, progress: Progress) -> Path:
    """The writer's ``DriveError`` turned into the stick problem it is (full, read-only,
    pulled), each saying that nothing was left half written."""
    try:
        return writer(data, folder, name, progress=progress)
    except DriveError as exc:
        code = getattr(exc.__cause__, "errno", None)
        if code in (errno.ENOSPC, errno.EDQUOT):
            raise StickFullError(f"{folder}: the stick is full ({name}, {len(data)} bytes, did "
                                 "not fit); nothing was left half written; free room on it or "
                                 "use another stick") from exc
        if code in (errno.EROFS, errno.EACCES, errno.EPERM):
            raise StickReadOnlyError(f"{folder}: the stick is read-only ({exc.__cause__}); "
                                     "nothing was written; slide its write-protect tab off or "
                                     "remount it read-write") from exc
        if not folder.is_dir():
            raise StickMissingError(f"{folder}: the stick went away while {name} was written; "
                                    "nothing was left half written; insert it again") from exc
        raise


def _check_room(folder: Path, size: int) -> None:
    if read_only(folder):
        raise StickReadOnlyError(f"{folder}: the stick is mounted read-only; nothing was "
                                 "written; slide its write-protect tab off or remount it "
                                 "read-write")
    space = room(folder)
    if space is not None and space[0] < size + SLACK:
        raise StickFullError(f"{folder}: the stick is full ({space[0]} bytes free, "
                             f"{size + SLACK} needed); nothing was written; free room on it or "
                             "use another stick")


def _sha256(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return ""


def _remove_dead_temporaries(folder: Path) -> None:
    """Delete temporaries of writers that died (``.knit-partial-PID-name``, PID gone)."""
    for path in folder.glob(TEMP_PREFIX + "*"):
        pid = path.name[len(TEMP_PREFIX):].split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
