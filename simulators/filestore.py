"""The simulated machine's file memory: partial uploads addressed by byte offset, then commit.

Contract with the host (see ``drivers/PROTOCOL.md``): the device acknowledges offset ``k`` only
once bytes ``0..k`` are durable, so after a reconnect (or a device reboot) the host resumes at
the offset the device reports, never earlier. Chunks beyond the contiguous end are not kept (the
host resends them); chunks before it are duplicates and ignored. ``commit`` is idempotent for the
same name and content, so a commit repeated after a lost reply stores the file once.

With ``store`` set, every committed file is also written to ``store/NAME`` byte for byte
(temporary file, fsync, rename), so a test can compare what arrived.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

from drivers.link.error_codes import ErrorCode
from planner.errors import MachineError

#: Names a file may have on the machine: no path separators, no leading dot, ≤ 64 bytes.
MAX_NAME = 64


class StoreError(MachineError):
    """An upload request the file memory cannot accept (``code`` names the protocol error)."""

    def __init__(self, message: str, *, code: ErrorCode):
        super().__init__(message)
        self.code = code


def check_name(name: str) -> str:
    if not name or len(name.encode("utf-8")) > MAX_NAME or name.startswith(".") \
            or any(c in name for c in "/\\\0") or name in (".", ".."):
        raise StoreError(f"file name {name!r} is not allowed: 1..{MAX_NAME} bytes, no '/', "
                         "'\\' or NUL, not starting with '.'", code=ErrorCode.BAD_NAME)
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
        self.store = Path(store) if store is not None else None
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
            _write_atomic(self.store / name, file.data)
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


def _write_atomic(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.part")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
