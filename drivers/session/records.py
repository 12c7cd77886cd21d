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
    sha256: str = ""  # hex digest of ``file`` as the machine holds it ("" if none)

    def to_dict(self) -> dict[str, object]:
        """The report for scripts (``machine status --json``) and the worker's reconcile."""
        return {"state": self.state, "file": self.file, "sha256": self.sha256,
                "course": self.course, "courses": self.courses, "pass": self.pass_,
                "carriers": list(self.carriers), "upload_offset": self.upload_offset,
                "fault": {"code": self.fault_code, "reason": self.fault_reason,
                          "course": self.fault_course} if self.fault_code else None}


@dataclass(frozen=True)
class UploadResult:
    name: str
    size: int
    sha256: str  # hex, as the machine reported it at verification
    resumes: int  # reconnects the upload survived
    seconds: float = 0.0  # from the first UPLOAD_BEGIN to the commit's reply
    resyncs: int = 0  # times the offset was asked again (bytes lost, malformed frames)
    malformed: int = 0  # malformed frames from the machine during the upload

    @property
    def goodput(self) -> float:
        """File bytes per second over the whole upload (retries and reconnects included)."""
        return self.size / self.seconds if self.seconds > 0 else 0.0


@dataclass(frozen=True)
class JobResult:
    name: str
    courses: int
