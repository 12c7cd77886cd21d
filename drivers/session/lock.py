"""``SessionLock``: the session's re-entrant lock, which knows whether another thread waits.

The thread that follows a job takes the lock once per step and gives it back in between so
that others may ask for status; but a thread that releases a lock and takes it again at once
usually wins it again (nothing hands it to the waiter), so a status call could wait for the
whole job. The follower asks ``contended`` after each step and, when someone waits, steps
aside for a moment.
"""

from __future__ import annotations

import threading
import time


class SessionLock:
    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._count_lock = threading.Lock()
        self._waiting = 0

    def __enter__(self) -> SessionLock:
        with self._count_lock:
            self._waiting += 1
        try:
            self._lock.acquire()
        finally:
            with self._count_lock:
                self._waiting -= 1
        return self

    def __exit__(self, *exc: object) -> None:
        self._lock.release()

    @property
    def contended(self) -> bool:
        """Some thread is waiting for the lock now."""
        return self._waiting > 0

    def yield_to_waiters(self, seconds: float = 0.002) -> None:
        """Called without holding the lock: let a waiting thread take it first."""
        if self.contended:
            time.sleep(seconds)
