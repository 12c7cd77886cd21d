"""Jobs: a mesh + planning parameters + machine profile, with its own folder and a state history.

``state`` holds the job life cycle (states and the allowed transitions), ``record`` the records
that cross module boundaries (``Job``, ``StateChange``; the plan parameters are the
planner's ``PlanParams``), ``folders`` the rule that
keeps every job folder inside the data root.
"""

from station.jobs.folders import JobFolderError, job_folder_name, resolve_job_folder
from station.jobs.record import Job, StateChange, params_from_dict, params_to_dict
from station.jobs.state import (
    HELD_BY_WORKER,
    RUNNABLE,
    TERMINAL,
    TRANSITIONS,
    JobState,
    JobStateError,
    check_transition,
)

__all__ = [
    "HELD_BY_WORKER",
    "RUNNABLE",
    "TERMINAL",
    "TRANSITIONS",
    "Job",
    "JobFolderError",
    "JobState",
    "JobStateError",
    "StateChange",
    "check_transition",
    "params_from_dict",
    "params_to_dict",
    "job_folder_name",
    "resolve_job_folder",
]
