"""File names a knitting machine's file list can show, and their uniqueness on one stick.

Machine file browsers show short names and many read the stick as FAT (case-insensitive), so
a stick name is a stem of 1..``MAX_STEM`` ASCII letters, digits, ``-`` or ``_`` and the
extension ``.dat``; two names that differ only in case are the same file on the stick.
A name the operator gives is checked (a clear error, never silently changed); a name made
from a job or a file is cleaned (accents dropped, other characters become ``_``).
"""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

from planner.errors import InputError

MAX_STEM = 16
SUFFIX = ".dat"
_STEM = re.compile(r"[A-Za-z0-9_-]+")


class StickNameError(InputError):
    """A name the machine's file list could not show (exit 3, nothing written)."""


def check_stick_name(name: str) -> str:
    """``name`` (``.dat`` added if missing) when a machine can show it; else why not."""
    if "/" in name or "\\" in name:
        raise StickNameError(f"--name {name!r}: a name on the stick cannot hold path "
                             f"separators; give a plain name such as sock-17.dat")
    stem = name[:-len(SUFFIX)] if name.lower().endswith(SUFFIX) else name
    if not stem or len(stem) > MAX_STEM or not _STEM.fullmatch(stem):
        raise StickNameError(f"--name {name!r}: a machine shows 1..{MAX_STEM} ASCII letters, "
                             f"digits, '-' or '_' before .dat; e.g. sock-17.dat")
    return stem + SUFFIX


def clean_stem(text: str, limit: int = MAX_STEM) -> str:
    """``text`` as a stick stem: ASCII (accents dropped), others ``_``, at most ``limit``."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", ascii_text).strip("_")
    return (stem or "program")[:limit]


def job_stick_name(job_id: int, job_name: str) -> str:
    """The default name of a job's program on the stick: its name and id (``sock-17.dat``)."""
    tail = f"-{job_id}"
    return clean_stem(job_name, MAX_STEM - len(tail)) + tail + SUFFIX


def file_stick_name(path: Path) -> str:
    """The default name of a ``.dat`` file exported as it is: its cleaned stem."""
    return clean_stem(path.stem) + SUFFIX


def clash(folder: Path, name: str) -> Path | None:
    """The file already on the stick under ``name`` in any letter case, or None."""
    want = name.lower()
    try:
        entries = list(folder.iterdir())
    except OSError:
        return None
    return next((p for p in entries if p.name.lower() == want), None)
