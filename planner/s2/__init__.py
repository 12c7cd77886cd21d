"""S2 (mixed-integer irregularity placement with automatic helix elimination) and the automatic
S1 pairing.

Modules: ``strategy`` (``plan_s2``, the loop), ``result`` (its records), ``form`` (one form and
its integers), ``green`` (the form's one factorisation and its cached columns), ``mover``
(exact move scores), ``moves`` (the helix loop's move families), ``fallbacks``, ``refine``,
``bands``, ``restore``, ``tracing``, ``knoppel`` (the start), ``cycles``, ``bound``,
``autopair``, ``wale_quality``, ``tolerances``."""

from planner.s2.result import IterationLog, S2Error, S2Result
from planner.s2.strategy import plan_s2

__all__ = ["IterationLog", "S2Error", "S2Result", "plan_s2"]
