"""Content hashes of job files, kept in the queue so a station refuses a file that changed.

In a shop the job folders live on a share every station reaches; a mesh edited in place or a
``program.dat`` swapped after planning would knit something nobody queued. ``add`` records the
SHA-256 of the inputs, the worker that plans records the program's, and a station checks them
before it plans or transfers (``check_files``).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

from station.queue.errors import JobFileChanged


def file_hash(path: Path) -> str:
    """SHA-256 (hex) of the file at ``path``."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def check_files(job_id: int, folder: Path, hashes: dict[str, str],
                names: Iterable[str]) -> None:
    """Raise ``JobFileChanged`` for the first of ``names`` (files in ``folder``) whose content
    is not what ``hashes`` recorded; a name without a recorded hash (a job queued before
    hashes were kept) is not checked."""
    for name in names:
        want = hashes.get(name)
        if want is None:
            continue
        try:
            got = file_hash(folder / name)
        except OSError as exc:
            raise JobFileChanged(f"job {job_id}: {folder / name}: cannot read it "
                                 f"({exc.strerror}); restore the file or queue the job again"
                                 ) from None
        if got != want:
            raise JobFileChanged(f"job {job_id}: {folder / name} changed since the queue "
                                 f"recorded it (sha256 {want[:12]}…, now {got[:12]}…); "
                                 "restore the file or queue the job again")
