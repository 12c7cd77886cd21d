"""Job folders: one per job under ``<data root>/jobs``, never anywhere else.

A folder name is ``<id>-<name>`` where the operator's name may hold letters, digits, ``-``,
``_`` and ``.`` only. Anything that could leave the data root (``..``, a path separator, an
absolute path, a drive letter, a NUL) is refused with an error instead of being "cleaned": a
name that was silently rewritten would hide a mistake or an attack. The resolved folder is also
checked to lie inside the data root, so a symlink planted under ``jobs/`` cannot redirect it.
"""

from __future__ import annotations

import re
from pathlib import Path

from planner.errors import InputError

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


class JobFolderError(InputError):
    """A job name or folder that is not allowed (it would leave the data root or is malformed)."""


def check_job_name(name: str) -> str:
    """Return ``name`` if it is a safe job name; raise ``JobFolderError`` saying why not."""
    if ".." in name or "/" in name or "\\" in name or "\0" in name or ":" in name:
        raise JobFolderError(f"job name {name!r} is refused: it contains '..', a path separator, "
                             "':' or NUL and could leave the data root; use letters, digits, "
                             "'-', '_' and '.'")
    if not _NAME.fullmatch(name):
        raise JobFolderError(f"job name {name!r} is refused: use 1-64 letters, digits, '-', '_' "
                             "or '.', starting with a letter or digit")
    return name


def job_folder_name(job_id: int, name: str) -> str:
    """The folder name of job ``job_id`` called ``name`` (validated)."""
    return f"{job_id:05d}-{check_job_name(name)}"


def resolve_job_folder(data_root: Path, folder: str) -> Path:
    """``data_root/jobs/folder`` as an absolute path, refused if it resolves outside the root."""
    if Path(folder).is_absolute() or folder != Path(folder).name or folder in ("", ".", ".."):
        raise JobFolderError(f"job folder {folder!r} is refused: it must be a single name inside "
                             f"{Path(data_root) / 'jobs'}")
    root = (Path(data_root) / "jobs").resolve()
    path = (root / folder).resolve()
    if path.parent != root:
        raise JobFolderError(f"job folder {folder!r} resolves to {path}, outside {root}")
    return path
