"""Scheduler: knit graph + machine profile -> V-bed knitout (see ``scheduler`` for the model).

``schedule_knitgraph`` makes the program, ``check_program`` runs it on the virtual bed and
``prove_fidelity`` rebuilds the fabric from it and compares it with the knit graph.
"""

from planner.schedule.errors import FidelityError, HelixError, ScheduleError
from planner.schedule.scheduler import FINISHES, ScheduleResult, schedule_knitgraph

__all__ = [
    "FINISHES",
    "FidelityError",
    "HelixError",
    "ScheduleError",
    "ScheduleResult",
    "schedule_knitgraph",
]
