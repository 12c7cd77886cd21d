"""Job folders are private to the station's user, whatever the umask.

A job folder holds the customer's garment and the program the machine will knit: at umask 000
it used to be world-writable, so another local user could swap ``program.dat``. Folders are
made 0700 and files 0600 explicitly (``chmod`` after creation, because the umask can only take
bits away from what ``mkdir``/``open`` ask for, never give back the ones it removed), files are
created with ``O_EXCL | O_NOFOLLOW`` (a link planted in the folder is refused, not followed),
and ``seal_folder`` puts everything a stage wrote back to those modes.
"""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

FOLDER_MODE = 0o700
FILE_MODE = 0o600
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


def make_private_folder(path: Path, *, exist_ok: bool = False) -> Path:
    """Create ``path`` (parents as needed) with mode 0700; an existing folder is made 0700."""
    path.mkdir(mode=FOLDER_MODE, parents=True, exist_ok=exist_ok)
    os.chmod(path, FOLDER_MODE)
    return path


def copy_private(src: Path, dst: Path) -> None:
    """Copy ``src`` to a new file ``dst`` with mode 0600 (never through a link at ``dst``)."""
    with open(src, "rb") as fin:
        fd = os.open(dst, _CREATE, FILE_MODE)
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "wb") as fout:
            shutil.copyfileobj(fin, fout)


def seal_folder(path: Path) -> None:
    """Folders under ``path`` (and itself) 0700, regular files 0600; links are not followed
    (their targets are not the station's to change)."""
    os.chmod(path, FOLDER_MODE)
    for root, dirs, files in os.walk(path, followlinks=False):
        for name in dirs + files:
            p = os.path.join(root, name)
            st = os.lstat(p)
            if stat.S_ISDIR(st.st_mode):
                os.chmod(p, FOLDER_MODE)
            elif stat.S_ISREG(st.st_mode):
                os.chmod(p, FILE_MODE)
