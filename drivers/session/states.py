"""The session state machine: one table of legal transitions and one chokepoint that makes them.

States follow the machine as the host sees it::

    disconnected → connecting → identified → idle → uploading → ready → knitting ⇄ paused
                                                                          ↓
                                                                finished / fault

Every change goes through ``StateMachine.transition`` (the only writer of ``state``): it checks
the table, logs ``session: X → Y (reason)`` and hands a ``StateChanged`` event to the emitter.
Losing the link is legal from every state (→ disconnected); after a reconnect the device's own
report decides where the session lands (identified → idle / ready / knitting / paused /
finished / fault), which is why ``identified`` may go almost anywhere.
"""

from __future__ import annotations

import enum
import logging
import threading
import time
from collections.abc import Callable

from drivers.session.errors import SessionStateError
from drivers.session.events import SessionEvent, StateChanged

log = logging.getLogger("drivers.session")


class SessionState(enum.Enum):
    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    IDENTIFIED = "identified"
    IDLE = "idle"
    UPLOADING = "uploading"
    READY = "ready"
    KNITTING = "knitting"
    PAUSED = "paused"
    FINISHED = "finished"
    FAULT = "fault"

    def __str__(self) -> str:
        return self.value


S = SessionState
#: The device-reported job states a session may land in after identification.
_DEVICE_STATES = {S.IDLE, S.READY, S.KNITTING, S.PAUSED, S.FINISHED, S.FAULT}

TRANSITIONS: dict[SessionState, frozenset[SessionState]] = {
    S.DISCONNECTED: frozenset({S.CONNECTING}),
    S.CONNECTING: frozenset({S.IDENTIFIED, S.DISCONNECTED}),
    S.IDENTIFIED: frozenset(_DEVICE_STATES | {S.UPLOADING, S.DISCONNECTED}),
    S.IDLE: frozenset({S.UPLOADING, S.READY, S.KNITTING, S.FAULT, S.DISCONNECTED}),
    S.UPLOADING: frozenset({S.READY, S.IDLE, S.FAULT, S.DISCONNECTED}),
    S.READY: frozenset({S.UPLOADING, S.KNITTING, S.IDLE, S.FAULT, S.DISCONNECTED}),
    S.KNITTING: frozenset({S.PAUSED, S.FINISHED, S.FAULT, S.IDLE, S.READY, S.DISCONNECTED}),
    S.PAUSED: frozenset({S.KNITTING, S.IDLE, S.READY, S.FAULT, S.DISCONNECTED}),
    S.FINISHED: frozenset({S.UPLOADING, S.KNITTING, S.READY, S.IDLE, S.FAULT,
                           S.DISCONNECTED}),
    S.FAULT: frozenset({S.IDLE, S.READY, S.UPLOADING, S.KNITTING, S.DISCONNECTED}),
}


class StateMachine:
    """Holds the current state; ``transition`` is the one place it changes."""

    def __init__(self, emit: Callable[[SessionEvent], None],
                 clock: Callable[[], float] = time.monotonic):
        self._state = S.DISCONNECTED
        self._emit = emit
        self._clock = clock
        self._lock = threading.Lock()
        self.history: list[StateChanged] = []

    @property
    def state(self) -> SessionState:
        return self._state

    def transition(self, new: SessionState, reason: str = "") -> bool:
        """Move to ``new``; a move to the current state is a no-op (returns False).

        Raises ``SessionStateError`` for a move the table does not allow: that is a bug in the
        session or a device reporting nonsense, never something to paper over.
        """
        with self._lock:
            old = self._state
            if new is old:
                return False
            if new not in TRANSITIONS[old]:
                raise SessionStateError(
                    f"session cannot go from {old} to {new}"
                    + (f" ({reason})" if reason else "")
                )
            self._state = new
            event = StateChanged(time=self._clock(), old=old, new=new, reason=reason)
            self.history.append(event)
        log.info("session: %s → %s%s", old, new, f" ({reason})" if reason else "")
        self._emit(event)
        return True

    def require(self, allowed: set[SessionState], action: str, hint: str = "") -> None:
        """Raise a clear error when ``action`` is asked for in a state that cannot do it."""
        if self._state not in allowed:
            names = ", ".join(sorted(s.value for s in allowed))
            raise SessionStateError(
                f"cannot {action} while the machine is {self._state} (needs: {names})"
                + (f"; {hint}" if hint else "")
            )
