"""Errors of the machine session (all ``MachineError``: the CLI exits with code 4)."""

from __future__ import annotations

from planner.errors import MachineError


class SessionStateError(MachineError):
    """An operation was asked for in a state that cannot do it (e.g. start with no file)."""


class MachineGoneError(MachineError):
    """The machine stopped answering and every reconnect attempt failed."""


class UploadError(MachineError):
    """The device refused the file or its verification did not match what was sent."""


class JobFaultError(MachineError):
    """The machine stopped the job with a fault (``code``, ``course``)."""

    def __init__(self, message: str, *, code: int, course: int):
        super().__init__(message)
        self.code = code
        self.course = course


class DeviceError(MachineError):
    """The device answered a request with an error code from the protocol's table."""

    def __init__(self, message: str, *, code: int):
        super().__init__(message)
        self.code = code


class FileRejectedError(DeviceError):
    """The machine refused the file as a program (header, sizes, option ranges): bad input."""

    exit_code = 3
