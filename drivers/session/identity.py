"""Who this host is to the machine, and the machine's shared token.

The machine is held by one host at a time (``simulators.ownership`` is the device side): the
HELLO names the host computer (``host_id``: ``$KNIT_STATION_HOST`` or the computer's name) and
the session (a random number kept across the session's reconnects). A machine that listens
beyond loopback wants its shared token in the HELLO: ``$KNIT_STATION_TOKEN``, or the first line
of a token file (``--token-file``).
"""

from __future__ import annotations

import os
import secrets
import socket
from pathlib import Path

from planner.errors import InputError


def host_id() -> str:
    """This computer's id for machine ownership (``$KNIT_STATION_HOST`` overrides)."""
    return os.environ.get("KNIT_STATION_HOST") or socket.gethostname() or "knit-station"


def host_description() -> str:
    """What the machine tells another host about the holder: program, pid, computer."""
    return f"knit-station pid {os.getpid()} on {socket.gethostname()}"


def new_session_id() -> int:
    return secrets.randbelow(0xFFFFFFFF) + 1


def read_token(path: str | Path | None = None) -> str:
    """The shared token: the first line of ``path``, else ``$KNIT_STATION_TOKEN``, else ""."""
    if path is None:
        return os.environ.get("KNIT_STATION_TOKEN", "")
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the token file: {exc}") from None
    token = text.strip().splitlines()[0].strip() if text.strip() else ""
    if not token:
        raise InputError(f"{path}: the token file is empty; put the machine's shared token on "
                         "its first line")
    return token
