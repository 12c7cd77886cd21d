"""``DrivePort``: the machine behind ``drive://DIR`` is a USB stick the operator carries.

The worker asks it for what it asks a machine (``station.machine_link.MachineLink``) and finds
``exports``: instead of transfer and knit it exports each planned job to the stick
(``station.stick.jobs.export_job``) and leaves it ``exported`` for the operator. It is always
idle; it cannot take an upload nor say what a machine knits (those raise ``MachineError``, so
start-up reconciliation leaves a job another port left on a machine ``interrupted``). The
snapshot is the stick's status (mounted, free space, files of ours), read at most once a
second because the worker asks for it with every progress report. ``folder://DIR`` is the same
port for a plain folder (a network share the machine reads), without the mount check.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from drivers.session.records import MachineStatus
from planner.errors import InputError, MachineError
from planner.progress import Progress
from station.jobs import JobState
from station.machine_link import LinkSnapshot
from station.queue import JobQueue
from station.stick.export import ExportRecord, Writer, write_to_drive
from station.stick.status import StickStatus, stick_status

SCHEMES = {"drive://": True, "folder://": False}  # scheme -> the folder must be a mount


def is_drive_port(port: str) -> bool:
    return port.startswith(tuple(SCHEMES))


def parse_drive_port(port: str) -> tuple[Path, bool]:
    """``drive:///media/usb`` -> (``/media/usb``, require a mount)."""
    for scheme, require_mount in SCHEMES.items():
        if port.startswith(scheme):
            folder = port[len(scheme):]
            if not folder.startswith("/"):
                raise InputError(f"port {port!r}: give the stick's absolute folder, e.g. "
                                 f"{scheme}/media/usb")
            return Path(folder), require_mount
    raise InputError(f"port {port!r} is not a stick port (drive://DIR or folder://DIR)")


class DrivePort:
    exports = True  # the worker exports to it instead of knitting

    def __init__(self, port: str, *, writer: Writer = write_to_drive,
                 clock: Callable[[], float] = time.monotonic):
        self.port = port
        self.folder, self.require_mount = parse_drive_port(port)
        self.writer = writer
        self._clock = clock
        self._status: tuple[float, StickStatus] | None = None

    def status(self, *, fresh: bool = False) -> StickStatus:
        now = self._clock()
        if fresh or self._status is None or now - self._status[0] >= 1.0:
            self._status = (now, stick_status(self.folder, require_mount=self.require_mount))
        return self._status[1]

    def snapshot(self) -> LinkSnapshot:
        st = self.status()
        counters = {"files": float(len(st.files))}
        if st.free is not None and st.total is not None:
            counters |= {"free_bytes": float(st.free), "total_bytes": float(st.total)}
        return LinkSnapshot(state=st.state, port=self.port, simulated=False, model="USB stick",
                            counters=counters)

    def export(self, queue: JobQueue, job_id: int, *, progress: Progress,
               expect: JobState) -> ExportRecord:
        from station.stick.jobs import export_job

        try:
            return export_job(queue, job_id, self.folder, require_mount=self.require_mount,
                              writer=self.writer, progress=progress, expect=expect)
        finally:
            self._status = None  # the next snapshot shows the new file and free space

    def is_idle(self) -> bool:
        return True

    def upload(self, name: str, data: bytes, on_progress) -> None:
        raise MachineError(f"{self.port} is a USB stick: it takes exports, not uploads")

    def machine_status(self) -> MachineStatus:
        raise MachineError(f"{self.port} is a USB stick: it cannot say what the machine knits; "
                           "check the fabric at the machine")

    def start(self, name: str, *, from_course: int) -> None:
        raise MachineError(f"{self.port} is a USB stick: start {name} at the machine")

    def follow(self, name: str, *, from_course: int, on_course, should_stop) -> int:
        raise MachineError(f"{self.port} is a USB stick: it cannot follow knitting")

    def close(self) -> None:
        pass
