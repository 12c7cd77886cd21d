"""Simulators: the software knitting machine (device side of the link protocol, virtual beds).
Imports ``planner`` and ``drivers``, never ``station``."""
