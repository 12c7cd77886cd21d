"""Level-set tracing of stripe forms into a knit graph (``trace_knitgraph``; see ``tracer``)."""

from planner.trace.texture import StripeTexture, TraceError
from planner.trace.tracer import TraceResult, WaleLevels, trace_knitgraph, wale_levels

__all__ = ["StripeTexture", "TraceError", "TraceResult", "WaleLevels", "trace_knitgraph",
           "wale_levels"]
