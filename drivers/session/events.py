"""Events a ``MachineSession`` hands to its subscribers (the CLI, the worker, the TUI).

Every event carries ``time`` (``time.monotonic()`` seconds on the host). Subscribers are plain
callables ``on_event(event)``; they run on the thread that drives the session, so a UI posts
them on to its own loop. Course and pass numbers are 1-based (course ``n`` of ``courses``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from drivers.session.states import SessionState


@dataclass(frozen=True)
class SessionEvent:
    time: float


@dataclass(frozen=True)
class StateChanged(SessionEvent):
    old: SessionState
    new: SessionState
    reason: str = ""


@dataclass(frozen=True)
class UploadProgress(SessionEvent):
    """``offset`` bytes of ``total`` acknowledged by the device (durable there)."""

    name: str
    offset: int
    total: int
    resumed: bool = False  # True on the first report after a reconnect


@dataclass(frozen=True)
class UploadCommitted(SessionEvent):
    name: str
    size: int
    sha256: str


@dataclass(frozen=True)
class KnitProgress(SessionEvent):
    """The machine finished course ``course`` of ``courses``; ``pass_`` carriage passes done."""

    name: str
    course: int
    courses: int
    pass_: int
    carriers: tuple[str, ...] = field(default=())


@dataclass(frozen=True)
class MachineFault(SessionEvent):
    """The machine stopped the job: ``code`` from the error table, ``course`` where it stopped."""

    code: int
    reason: str
    course: int


@dataclass(frozen=True)
class JobFinished(SessionEvent):
    name: str
    courses: int


@dataclass(frozen=True)
class LinkLost(SessionEvent):
    """The transport failed; ``attempt`` counts reconnects tried so far for this loss."""

    reason: str
    attempt: int
