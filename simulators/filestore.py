"""The simulated machine's file memory: partial uploads addressed by byte offset, then commit.

Contract with the host (see ``drivers/PROTOCOL.md``): the device acknowledges offset ``k`` only
once bytes ``0..k`` are durable, so after a reconnect (or a device reboot) the host resumes at
the offset the device reports, never earlier. Chunks beyond the contiguous end are not kept (the
host resends them); chunks before it are duplicates and ignored. ``commit`` is idempotent for the
same name and content, so a commit repeated after a lost reply stores the file once.

With ``store`` set, every committed file is also written to ``store/NAME`` byte for byte
(temporary file, fsync, rename), so a test can compare what arrived. The store never follows a
link inside that folder: its temporary files are its own (random name, ``O_EXCL`` and
``O_NOFOLLOW``, mode 0600), so a link planted at ``.NAME.part`` or ``NAME`` cannot make an upload
overwrite a file elsewhere.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

from drivers.link.error_codes import ErrorCode
from drivers.session.names import name_problem, rule
from planner.errors import InputError, MachineError

#: How the store creates its temporary files: a new file only, never through a link.
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


class StoreError(MachineError):
    """An upload request the file memory cannot accept (``code`` names the protocol error)."""

    def __init__(self, message: str, *, code: ErrorCode):
        super().__init__(message)
        self.code = code


def check_name(name: str) -> str:
    problem = name_problem(name)
    if problem is not None:
        raise StoreError(f"file name {name!r} is not allowed: {problem} ({rule()})",
                         code=ErrorCode.BAD_NAME)
    return name


@dataclass
class Partial:
    name: str
    size: int
    sha256: str  # hex digest the host announced
    data: bytearray = field(default_factory=bytearray)


@dataclass
class Committed:
    name: str
    data: bytes
    sha256: str


class FileStore:
    def __init__(self, capacity: int, store: Path | None = None):
        self.capacity = capacity
        self.store = _check_store_folder(Path(store)) if store is not None else None
        self.partials: dict[str, Partial] = {}
        self.files: dict[str, Committed] = {}
        self.commit_log: list[tuple[str, str]] = []  # (name, sha256) per real commit

    def begin(self, name: str, size: int, sha256: str) -> int:
        """Open (or re-open) an upload; returns the offset the host should continue from."""
        check_name(name)
        if size < 0 or size > self.capacity:
            raise StoreError(f"{name}: {size} bytes do not fit the machine memory "
                             f"({self.capacity} bytes)", code=ErrorCode.TOO_LARGE)
        part = self.partials.get(name)
        if part is not None and part.size == size and part.sha256 == sha256:
            return len(part.data)
        self.partials[name] = Partial(name, size, sha256)
        return 0

    def write(self, name: str, offset: int, data: bytes) -> int:
        """Take the chunk at ``offset``; returns the contiguous offset now held."""
        part = self._partial(name)
        end = offset + len(data)
        if offset < 0 or end > part.size:
            raise StoreError(f"{name}: chunk {offset}..{end} lies outside the announced "
                             f"{part.size} bytes", code=ErrorCode.OFFSET_GAP)
        held = len(part.data)
        if offset <= held < end:
            part.data += data[held - offset:]
        return len(part.data)

    def verify(self, name: str) -> tuple[int, str]:
        """Length and SHA-256 (hex) of what has arrived for ``name``."""
        part = self.partials.get(name)
        if part is None and name in self.files:
            f = self.files[name]
            return len(f.data), f.sha256
        part = self._partial(name)
        return len(part.data), hashlib.sha256(part.data).hexdigest()

    def commit(self, name: str, sha256: str) -> tuple[Committed, bool]:
        """Make the upload a file; returns ``(file, new)`` (``new`` False for a repeat)."""
        done = self.files.get(name)
        if name not in self.partials and done is not None and done.sha256 == sha256:
            return done, False
        part = self._partial(name)
        got = hashlib.sha256(part.data).hexdigest()
        if len(part.data) != part.size or got != sha256:
            raise StoreError(f"{name}: cannot commit, holds {len(part.data)} of {part.size} "
                             f"bytes with SHA-256 {got[:16]}…, expected {sha256[:16]}…",
                             code=ErrorCode.VERIFY_MISMATCH)
        file = Committed(name, bytes(part.data), got)
        if self.store is not None:
            _write_atomic(self.store, name, file.data)
        del self.partials[name]
        self.files[name] = file
        self.commit_log.append((name, got))
        return file, True

    def discard(self, name: str) -> None:
        self.partials.pop(name, None)

    def _partial(self, name: str) -> Partial:
        part = self.partials.get(name)
        if part is None:
            raise StoreError(f"{name}: no upload in progress; begin one first",
                             code=ErrorCode.NO_UPLOAD)
        return part


class StoreFolderError(InputError):
    """The ``--store`` folder cannot be used as given (exit 3: name another folder)."""


def _check_store_folder(store: Path) -> Path:
    """The store folder itself must not be a link either: one planted at a predictable path
    (``/tmp/store``) would send every upload into the folder it points to."""
    if store.is_symlink():
        raise StoreFolderError(f"store {store} is a symbolic link (to {os.path.realpath(store)})"
                               "; the store never follows links: give the real folder")
    if store.exists() and not store.is_dir():
        raise StoreFolderError(f"store {store} exists and is not a folder; give a folder")
    return store


def _write_atomic(store: Path, name: str, data: bytes) -> None:
    """Write ``store/name`` so no planted link can redirect it: the temporary file is one the
    store makes itself (a random name, ``O_CREAT | O_EXCL | O_NOFOLLOW``, mode 0600), all
    names are looked up relative to the store's own directory handle, and the rename replaces
    whatever sits at ``name`` (a link there is replaced, its target never written)."""
    try:
        store.mkdir(mode=0o700, parents=True, exist_ok=True)
        dir_fd = os.open(store, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError as exc:
        raise StoreError(f"{name}: cannot open the store {store}: {exc.strerror}",
                         code=ErrorCode.STORAGE_FULL) from None
    made = None  # the temporary file this call created (only that one is ever removed)
    try:
        fd = -1
        for _ in range(16):  # a clash with a planted name is retried under a new name
            tmp = f".{name}.{secrets.token_hex(8)}.part"
            try:
                fd = os.open(tmp, _CREATE, 0o600, dir_fd=dir_fd)
                made = tmp
                break
            except FileExistsError:
                continue
        if made is None:
            raise FileExistsError(errno.EEXIST, "no free temporary name")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(made, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
        made = None
        os.fsync(dir_fd)  # the rename itself survives a power cut
    except OSError as exc:
        raise StoreError(f"{name}: cannot write it into the store {store}: {exc.strerror}",
                         code=ErrorCode.STORAGE_FULL) from None
    finally:
        if made is not None:
            with contextlib.suppress(OSError):
                os.unlink(made, dir_fd=dir_fd)
        os.close(dir_fd)
