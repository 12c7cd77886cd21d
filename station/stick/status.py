"""``StickStatus``: what the machine screen shows for a stick port (no Textual here)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from planner.errors import KnitStationError
from station.stick.manifest import StickEntry, read_manifest
from station.stick.mount import mount_problem, read_only, room


@dataclass(frozen=True)
class StickStatus:
    folder: str
    mounted: bool
    problem: str = ""  # why it cannot take a program now ("" = it can)
    read_only: bool = False
    free: int | None = None
    total: int | None = None
    files: tuple[StickEntry, ...] = ()  # ours, as the manifest lists them and still on it

    @property
    def state(self) -> str:
        if not self.mounted:
            return "no stick"
        return "read-only" if self.read_only else "stick mounted"


def stick_status(folder: Path, *, require_mount: bool = True) -> StickStatus:
    problem = mount_problem(folder, require_mount=require_mount)
    if problem is not None:
        return StickStatus(str(folder), mounted=False, problem=problem)
    ro = read_only(folder)
    space = room(folder)
    try:
        present = {p.name for p in folder.iterdir()}
        files = tuple(e for e in read_manifest(folder) if e.name in present)
        why = "mounted read-only" if ro else ""
    except (OSError, KnitStationError) as exc:
        files, why = (), str(exc)
    return StickStatus(str(folder), mounted=True, problem=why, read_only=ro,
                       free=space[0] if space else None, total=space[1] if space else None,
                       files=files)


def size_text(n: int | None) -> str:
    if n is None:
        return "?"
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"
