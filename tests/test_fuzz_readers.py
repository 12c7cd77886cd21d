"""Every reader is total: damaged files, flags and link bytes give a result or a one-line
project error with the right exit code, never a traceback (issue 13, item 6).

The default run tries a few dozen cases per reader (seconds); the slow campaign tries 1,000 per
reader (``-m slow``). ``python -m benchmarks.fuzz`` prints the counts. Targets and mutations:
``tests/fuzz_targets.py``, ``tests/fuzz_mutations.py``.
"""

from __future__ import annotations

import pytest
from fuzz_targets import Target, check, targets
from hypothesis import HealthCheck, given, settings

TARGETS = {t.name: t for t in targets()}
QUICK = 30
CAMPAIGN = 1000
_SETTINGS = dict(deadline=None, derandomize=False, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                        HealthCheck.filter_too_much])


def _run(target: Target, examples: int) -> None:
    """At least ``examples`` cases: hypothesis may end a run early (a space it believes
    exhausted, too many oversized draws), so runs repeat, each with new random cases, until
    that many were tried; a reader whose cases really run out fails."""
    seen: list[int] = []
    for _ in range(5):
        @settings(max_examples=examples - len(seen), **_SETTINGS)
        @given(case=target.cases())
        def one(case):
            seen.append(1)
            check(target, case)

        one()
        if len(seen) >= examples:
            return
    raise AssertionError(f"{target.name}: only {len(seen)} of {examples} cases could be made")


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_reader_is_total(name):
    _run(TARGETS[name], QUICK)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TARGETS))
def test_reader_campaign(name):
    _run(TARGETS[name], CAMPAIGN)


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_seeds_are_accepted(name):
    """The damage starts from inputs the reader accepts, so cases reach past its first check."""
    target = TARGETS[name]
    for seed in target.seeds():
        target.run(seed)


def test_frame_seeds_decode_to_frames():
    from drivers.link.frame import Frame, FrameDecoder

    for seed in TARGETS["link frames"].seeds():
        events = FrameDecoder().feed(seed)
        assert events and all(isinstance(e, Frame) for e in events)
