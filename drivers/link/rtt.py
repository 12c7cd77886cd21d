"""Retransmission timeout from measured round trips (Jacobson/Karels, RFC 6298).

srtt <- 7/8 srtt + 1/8 r, rttvar <- 3/4 rttvar + 1/4 |srtt - r| (first sample: srtt = r,
rttvar = r / 2); rto = clamp(srtt + max(granularity, 4 rttvar), min_rto, max_rto). A timeout
doubles rto (exponential backoff) until the next valid sample. Callers feed only samples of frames
sent once (Karn's rule), so a retransmitted frame never shortens the timer.
"""

from __future__ import annotations


class RttEstimator:
    def __init__(self, initial_rto: float = 1.0, min_rto: float = 0.02, max_rto: float = 5.0,
                 granularity: float = 0.01):
        if not 0 < min_rto <= initial_rto <= max_rto:
            raise ValueError("need 0 < min_rto <= initial_rto <= max_rto")
        self.min_rto = min_rto
        self.max_rto = max_rto
        self.granularity = granularity
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.rto = initial_rto

    def sample(self, rtt: float) -> None:
        rtt = max(rtt, 0.0)
        if self.srtt is None:
            self.srtt = rtt
            self.rttvar = rtt / 2
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt
        self.rto = self._clamp(self.srtt + max(self.granularity, 4 * self.rttvar))

    def restore(self) -> None:
        """Undo the backoff once frames get through again, even if no clean sample exists
        (on a lossy line nearly every frame is resent, and Karn's rule then leaves none)."""
        if self.srtt is not None:  # halve toward the estimate: the estimate may be stale
            base = self.srtt + max(self.granularity, 4 * self.rttvar)
            self.rto = self._clamp(max(base, self.rto / 2))

    def backoff(self) -> None:
        self.rto = self._clamp(2 * self.rto)

    def _clamp(self, value: float) -> float:
        return min(self.max_rto, max(self.min_rto, value))
