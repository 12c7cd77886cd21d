"""Session state machine (one chokepoint, table of legal moves) and the reconnect policy."""

from __future__ import annotations

import logging

import pytest

from drivers.session.errors import SessionStateError
from drivers.session.events import StateChanged
from drivers.session.retry import RetryPolicy
from drivers.session.states import TRANSITIONS, SessionState, StateMachine

S = SessionState


def test_transition_logs_emits_and_records(caplog):
    seen = []
    sm = StateMachine(seen.append, clock=lambda: 12.5)
    with caplog.at_level(logging.INFO, logger="drivers.session"):
        assert sm.transition(S.CONNECTING, "open port")
    assert sm.state is S.CONNECTING
    assert seen == [StateChanged(time=12.5, old=S.DISCONNECTED, new=S.CONNECTING,
                                 reason="open port")]
    assert sm.history == seen
    assert "disconnected → connecting (open port)" in caplog.text
    assert sm.transition(S.CONNECTING) is False and len(seen) == 1  # same state: no event


def test_illegal_transition_raises_and_changes_nothing():
    seen = []
    sm = StateMachine(seen.append)
    with pytest.raises(SessionStateError, match="from disconnected to knitting"):
        sm.transition(S.KNITTING)
    assert sm.state is S.DISCONNECTED and seen == []


def test_the_whole_job_path_is_legal_and_every_state_can_lose_the_link():
    sm = StateMachine(lambda e: None)
    for s in (S.CONNECTING, S.IDENTIFIED, S.IDLE, S.UPLOADING, S.READY, S.KNITTING, S.PAUSED,
              S.KNITTING, S.FINISHED):
        sm.transition(s)
    for s in S:
        if s is not S.DISCONNECTED:
            assert S.DISCONNECTED in TRANSITIONS[s], s
    assert set(TRANSITIONS) == set(S)


def test_require_names_state_and_hint():
    sm = StateMachine(lambda e: None)
    with pytest.raises(SessionStateError) as info:
        sm.require({S.READY}, "start", "upload a file first")
    assert str(info.value) == ("cannot start while the machine is disconnected (needs: ready); "
                               "upload a file first")


def test_retry_policy_backs_off_within_bounds():
    assert list(RetryPolicy(attempts=5, first_delay=0.1, factor=2, max_delay=0.5).delays()) \
        == pytest.approx([0.1, 0.2, 0.4, 0.5, 0.5])
    assert list(RetryPolicy(attempts=0).delays()) == []
    with pytest.raises(ValueError):
        RetryPolicy(attempts=-1)
    with pytest.raises(ValueError):
        RetryPolicy(factor=0.5)
