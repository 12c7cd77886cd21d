"""Scheduler: knit graph + machine profile -> V-bed knitout (see ``scheduler`` for the model).

``schedule_knitgraph`` makes the program, ``check_program`` runs it on the virtual bed
(``planner.knitout.bed``) and ``prove_fidelity`` rebuilds the fabric from it and proves it
equals the knit graph. Modules: ``rows`` (course order for the yarn), ``layout`` and
``needles`` (half-gauge needle layout), ``gaps`` (a short row's stitches brought together
where they lie too far apart to float between), ``transfers`` (moves within the racking limit),
``finish`` (bind-off, waste yarn), ``builder`` (knitout writing), ``fidelity``, ``generators``
(test and benchmark graphs).
"""

from planner.schedule.errors import FidelityError, HelixError, ScheduleError
from planner.schedule.fidelity import FidelityReport, check_program, prove_fidelity
from planner.schedule.scheduler import FINISHES, ScheduleResult, schedule_knitgraph

__all__ = [
    "FINISHES",
    "FidelityError",
    "FidelityReport",
    "HelixError",
    "ScheduleError",
    "ScheduleResult",
    "check_program",
    "prove_fidelity",
    "schedule_knitgraph",
]
