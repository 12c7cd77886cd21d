"""Records a ``MachineSession`` returns (what the machine is, what it reports, what was done)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MachineInfo:
    """From the identification exchange (IDENT)."""

    model: str
    gauge: int
    needles: int
    firmware: str
    protocol: str  # "major.minor" the machine speaks
    max_file: int  # largest file its store takes, bytes


@dataclass(frozen=True)
class MachineStatus:
    """The machine's own report (STATUS_REPORT) plus the last fault the session heard of."""

    state: str  # the device's state name: idle, uploading, ready, knitting, paused, ...
    file: str
    course: int  # last completed course (0 before the first)
    courses: int
    pass_: int  # carriage passes done
    carriers: tuple[str, ...]
    upload_offset: int  # bytes the machine holds of an open upload
    fault_code: int = 0
    fault_reason: str = ""
    fault_course: int = 0


@dataclass(frozen=True)
class UploadResult:
    name: str
    size: int
    sha256: str  # hex, as the machine reported it at verification
    resumes: int  # reconnects the upload survived


@dataclass(frozen=True)
class JobResult:
    name: str
    courses: int
