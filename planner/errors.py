"""The project's error hierarchy (every layer raises these or subclasses of them).

Messages follow one rule: say *what* is wrong, *where* (file, line, face, edge, byte offset) and
*how to fix it*. ``exit_code`` is what the CLI returns for an error of that kind, so scripts can
tell bad input (3) from a machine or link problem (4) and from an internal failure (1).
"""

from __future__ import annotations


class KnitStationError(Exception):
    """Root of every error the product raises on purpose."""

    exit_code = 1


class InputError(KnitStationError):
    """The user's input (a file, a flag, a constraint) cannot be used as given."""

    exit_code = 3


class LineError(InputError):
    """Bad input in a line-oriented text file; the message starts with ``path:line:``."""

    def __init__(self, message: str, *, line: int | None = None, path: str | None = None):
        self.line = line
        self.path = path
        where = ""
        if path is not None:
            where = f"{path}:"
        if line is not None:
            where += f"{line}:"
        super().__init__(f"{where} {message}" if where else message)
        self.reason = message


class KnitoutError(LineError):
    """A knitout program is malformed or breaks a machine rule (names the knitout line)."""


class KnitGraphFormatError(LineError):
    """A knit-graph text file does not follow the 10-column layout (names the line)."""


class ProfileError(InputError):
    """A machine profile (TOML) has an unknown key or a value out of range."""


class MachineError(KnitStationError):
    """The machine, the link to it or the simulator reported a problem."""

    exit_code = 4
