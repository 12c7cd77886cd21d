"""Planner: mesh → time function → spinning forms → constraints → solve → knit graph → schedule.

This package is the bottom layer: it imports nothing from ``drivers``, ``simulators`` or
``station``. It also holds the one model of a knitting program (``planner.knitout``) and of a
knit graph (``planner.knitgraph``), which the upper layers reuse.
"""
