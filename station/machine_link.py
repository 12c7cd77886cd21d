"""What the worker needs from a machine, as one small interface (``MachineLink``).

The worker never talks to a transport: it asks a ``MachineLink`` whether the machine is idle,
uploads a ``.dat`` under a name, starts it from a course and follows it while being told about
each finished course, asks what the machine holds and does (start-up reconciliation), and
reads a snapshot (link state, health counters) to publish for the UI. The real
implementation wraps ``drivers.session.MachineSession`` (``station.session_link``); tests of
the worker's control flow may pass their own object with these methods.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from drivers.session.records import MachineStatus
from planner.errors import MachineError


class KnitStopped(MachineError):
    """Knitting was stopped on request (worker stop or job cancelled) at ``course``."""

    def __init__(self, message: str, *, course: int):
        super().__init__(message)
        self.course = course


@dataclass(frozen=True)
class LinkSnapshot:
    """The machine as the host last saw it (published to the UI through the queue database)."""

    state: str  # the session state name (disconnected, idle, uploading, knitting, fault, ...)
    port: str
    simulated: bool
    model: str = ""
    firmware: str = ""
    counters: dict[str, float] = field(default_factory=dict)  # bytes, frames, retransmits, ...

    def to_dict(self) -> dict:
        return {"state": self.state, "port": self.port, "simulated": self.simulated,
                "model": self.model, "firmware": self.firmware, "counters": dict(self.counters)}


class MachineLink(Protocol):
    def snapshot(self) -> LinkSnapshot: ...

    def is_idle(self) -> bool:
        """True when the machine can take a new file (no job loaded or running)."""

    def upload(self, name: str, data: bytes, on_progress: Callable[[int, int], None]) -> None:
        """Transfer ``data`` as ``name`` and return once the machine verified and committed it.
        Raises ``MachineError`` on failure (the worker retries)."""

    def machine_status(self) -> MachineStatus:
        """The machine's own report: state, file and its SHA-256, course, fault."""

    def start(self, name: str, *, from_course: int) -> None:
        """Start ``name`` from ``from_course`` (0 = start); returns once the machine
        acknowledged it (``MachineError`` if it refused or could not be reached)."""

    def follow(self, name: str, *, from_course: int, on_course: Callable[[int, int], None],
               should_stop: Callable[[], bool]) -> int:
        """Follow the running job ``name``; calls ``on_course(course, courses)`` after each
        finished course; returns the number of courses. Raises ``KnitStopped`` when
        ``should_stop()`` turned true, ``MachineError`` with a ``course`` attribute on a fault."""

    def pause(self) -> None:
        """Pause the running job at the machine (the operator asked, through the queue)."""

    def resume(self) -> None:
        """Resume a paused job."""

    def close(self) -> None: ...
