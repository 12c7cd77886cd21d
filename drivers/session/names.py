"""The rule for a file name on the machine, shared by the host and the device.

A name is 1..``MAX_NAME`` bytes of UTF-8, holds no ``/``, ``\\`` or NUL and does not start with
``.`` (so it can never leave the machine's store or hide there as a dot file). The host checks
it before it opens the link (``send --name``, ``machine start NAME``), so a bad name costs no
upload; the device checks it again, because it cannot trust any host.
"""

from __future__ import annotations

from planner.errors import InputError

MAX_NAME = 64


class FileNameError(InputError):
    """A name the machine's store would refuse (exit 3: fix the name, nothing was sent)."""


def name_problem(name: str) -> str | None:
    """Why ``name`` is not a machine file name, or None when it is one."""
    if not name:
        return "it is empty"
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        return "it is not UTF-8 text (a lone surrogate)"
    if size > MAX_NAME:
        return f"it is {size} bytes long, the machine keeps at most {MAX_NAME}"
    if name.startswith("."):
        return "it starts with '.'"
    bad = next((c for c in name if c in "/\\\0"), None)
    if bad is not None:
        return f"it contains {bad!r}"
    return None


def rule() -> str:
    return f"1..{MAX_NAME} bytes, no '/', '\\' or NUL, not starting with '.'"


def check_file_name(name: str) -> str:
    """``name`` if the machine would accept it; else a ``FileNameError`` saying why."""
    problem = name_problem(name)
    if problem is not None:
        raise FileNameError(f"file name {name!r} is not allowed on the machine: {problem} "
                            f"({rule()}); choose another with --name")
    return name
