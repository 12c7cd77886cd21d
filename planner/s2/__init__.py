"""S2 (mixed-integer irregularity placement with automatic helix elimination) and the automatic
S1 pairing (``strategy``, ``knoppel``, ``cycles``)."""

from planner.s2.strategy import IterationLog, S2Error, S2Result, plan_s2

__all__ = ["IterationLog", "S2Error", "S2Result", "plan_s2"]
