"""Where the queue lives: ``sqlite:///PATH`` (the embedded default, ``<data_root>/queue.sqlite3``)
or ``postgresql://USER[:PASSWORD]@HOST[:PORT]/DB`` (one queue shared by a shop of stations).

The URL comes from the config key ``queue`` or ``--queue URL``; anything else is refused with
the two forms it may take. Passwords never reach a message: ``QueueURL.shown`` hides them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from planner.errors import InputError

SQLITE_NAME = "queue.sqlite3"
_FORMS = "use sqlite:///PATH or postgresql://USER@HOST:PORT/DB"


@dataclass(frozen=True)
class QueueURL:
    engine: str  # "sqlite" | "postgresql"
    target: str  # the SQLite file path, or the libpq URL
    shown: str  # for messages and listings (no password)


def default_url(data_root: Path) -> QueueURL:
    path = Path(data_root).expanduser().resolve() / SQLITE_NAME
    return QueueURL("sqlite", str(path), f"sqlite://{path}")


def parse_queue_url(text: str | None, data_root: Path) -> QueueURL:
    """The queue named by ``text`` (None or "" = the SQLite file under ``data_root``)."""
    if not text:
        return default_url(data_root)
    if not isinstance(text, str):
        raise InputError(f"queue URL {text!r} must be a string; {_FORMS}")
    if text.startswith("sqlite://"):
        rest = text[len("sqlite://"):]
        if not rest.startswith("/") or rest in ("/", "//"):
            raise InputError(f"queue URL {text!r}: an SQLite queue needs a file path, "
                             "sqlite:///abs/path/queue.sqlite3 (three slashes)")
        path = Path(rest).expanduser()
        return QueueURL("sqlite", str(path), f"sqlite://{path}")
    if text.startswith(("postgresql://", "postgres://")):
        parts = urlsplit(text)
        try:
            port = parts.port
        except ValueError:
            raise InputError(f"queue URL {_hide(text)!r}: the port is not a number 1..65535; "
                             f"{_FORMS}") from None
        db = parts.path.lstrip("/")
        if not parts.hostname or not db or "/" in db:
            raise InputError(f"queue URL {_hide(text)!r}: needs a host and a database name; "
                             f"{_FORMS}")
        del port  # checked above: a bad port is refused here, not deep in libpq
        return QueueURL("postgresql", text, _hide(text))
    scheme = text.split(":", 1)[0] if ":" in text else ""
    what = f"unknown scheme {scheme!r}" if scheme else "no scheme"
    raise InputError(f"queue URL {_hide(text)!r}: {what}; {_FORMS}")


def _hide(text: str) -> str:
    """``text`` with the password part of its user info replaced by ``***``."""
    parts = urlsplit(text)
    if parts.password is None:
        return text
    user = parts.username or ""
    host = parts.netloc.rsplit("@", 1)[1]
    return parts._replace(netloc=f"{user}:***@{host}").geturl()
