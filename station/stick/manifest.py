"""``knit-station.json`` on the stick: which of its files are ours and what they are.

Any station that gets the stick back can tell which job each file came from, its hash (is it
still the file we wrote?), courses, yarns and when it was written. The manifest is rewritten
through the same atomic stick writer as the programs; entries of files no longer on the stick
(deleted at the machine) are dropped when it is rewritten.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from planner.errors import InputError

MANIFEST = "knit-station.json"
FORMAT = 1


class ManifestError(InputError):
    """The stick's manifest cannot be read as ours (names the file and the fix)."""


@dataclass(frozen=True)
class StickEntry:
    name: str  # file name on the stick
    sha256: str
    size: int
    courses: int
    yarns: tuple[str, ...]
    written: str  # UTC, ISO 8601
    job: int | None = None  # job id at the station that wrote it (None: a file exported as is)
    job_name: str = ""
    station: str = ""  # host and data root of the station that wrote it


def read_manifest(folder: Path) -> list[StickEntry]:
    """The entries on the stick (none when it has no manifest)."""
    path = folder / MANIFEST
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError) as exc:
        raise ManifestError(f"{path}: cannot read the stick's manifest ({exc}); move it "
                            "away and export again") from None
    try:
        doc = json.loads(text)
        return [StickEntry(**(e | {"yarns": tuple(e["yarns"])})) for e in doc["files"]]
    except (ValueError, KeyError, TypeError) as exc:
        raise ManifestError(f"{path}: not a knit-station manifest ({exc}); move it away and "
                            "export again") from None


def with_entry(entries: list[StickEntry], entry: StickEntry, folder: Path) -> list[StickEntry]:
    """``entries`` with ``entry`` in place of any of the same name (any case), without the
    entries whose file is gone from the stick."""
    on_stick = {p.name.lower() for p in folder.iterdir()}
    kept = [e for e in entries if e.name.lower() != entry.name.lower()
            and e.name.lower() in on_stick]
    return sorted(kept + [entry], key=lambda e: e.name.lower())


def manifest_bytes(entries: list[StickEntry]) -> bytes:
    doc = {"format": FORMAT, "written_by": "knit-station",
           "files": [asdict(e) | {"yarns": list(e.yarns)} for e in entries]}
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


def entry_for(entries: list[StickEntry], name: str) -> StickEntry | None:
    return next((e for e in entries if e.name.lower() == name.lower()), None)
