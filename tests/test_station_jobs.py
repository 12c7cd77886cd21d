"""Job life cycle table and job-folder safety."""

from __future__ import annotations

import os

import pytest

from planner.pipeline import PlanParams
from station.jobs import (
    HELD_BY_WORKER,
    TRANSITIONS,
    JobFolderError,
    JobState,
    JobStateError,
    check_transition,
    job_folder_name,
    params_from_dict,
    params_to_dict,
    resolve_job_folder,
)
from station.jobs.state import RETRYABLE, RUNNABLE


def test_every_state_has_a_row_and_happy_path_is_allowed():
    assert set(TRANSITIONS) == set(JobState)
    path = ["queued", "planning", "planned", "transferring", "ready", "knitting", "done"]
    for a, b in zip(path, path[1:], strict=False):
        check_transition(1, JobState(a), JobState(b))


def test_done_is_final_and_message_names_job_and_states():
    with pytest.raises(JobStateError, match=r"job 7: cannot go from done to queued"):
        check_transition(7, JobState.DONE, JobState.QUEUED)


def test_every_held_state_can_be_interrupted_and_every_stop_retried():
    for s in HELD_BY_WORKER:
        assert JobState.INTERRUPTED in TRANSITIONS[s]
    for s in RETRYABLE:
        assert TRANSITIONS[s] & RUNNABLE


@pytest.mark.parametrize("name", ["../evil", "..", "a/b", "a\\b", "/etc", "c:x", "a\0b",
                                  "x/../../y"])
def test_job_name_that_could_escape_is_refused(name):
    with pytest.raises(JobFolderError, match="refused"):
        job_folder_name(3, name)


def test_job_folder_name_is_id_and_name():
    assert job_folder_name(3, "sleeve-1.v2") == "00003-sleeve-1.v2"


@pytest.mark.parametrize("bad", ["", "-x", "a b", "x" * 65])
def test_malformed_names_refused(bad):
    with pytest.raises(JobFolderError):
        job_folder_name(1, bad)


def test_resolve_refuses_dotdot_and_symlink_escape(tmp_path):
    root = tmp_path / "root"
    (root / "jobs").mkdir(parents=True)
    assert resolve_job_folder(root, "00001-a") == (root / "jobs" / "00001-a").resolve()
    for bad in ["../x", "..", "/tmp/x", "a/b"]:
        with pytest.raises(JobFolderError):
            resolve_job_folder(root, bad)
    os.symlink(tmp_path, root / "jobs" / "00002-link")
    with pytest.raises(JobFolderError, match="outside"):
        resolve_job_folder(root, "00002-link")


def test_plan_params_round_trip_and_unknown_key():
    p = PlanParams(start=(1,), end=(0, 2), course_height=3.5, strategy="s2")
    assert params_from_dict(params_to_dict(p)) == p
    with pytest.raises(Exception, match="unknown key"):
        params_from_dict({"strat": [0]})
