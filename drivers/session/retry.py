"""Reconnect policy: bounded attempts with exponential backoff (no jitter: tests are exact).

Delay before attempt ``k`` (1-based) is ``min(max_delay, first_delay * factor ** (k - 1))``;
``attempts`` bounds how many reconnects one link loss may cost before the session gives up
with ``MachineGoneError``. The session passes the policy in; nothing here sleeps by itself.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass


@dataclass(frozen=True)
class RetryPolicy:
    attempts: int = 5
    first_delay: float = 0.05
    factor: float = 2.0
    max_delay: float = 2.0

    def __post_init__(self) -> None:
        if self.attempts < 0:
            raise ValueError(f"attempts must be >= 0, got {self.attempts}")
        if self.first_delay < 0 or self.max_delay < 0 or self.factor < 1:
            raise ValueError("delays must be >= 0 and factor >= 1")

    def delays(self) -> Iterator[float]:
        """The wait before each reconnect attempt, ``attempts`` values in all."""
        for k in range(self.attempts):
            yield min(self.max_delay, self.first_delay * self.factor ** k)
