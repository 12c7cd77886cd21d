"""``SessionLink``: the courses the machine finished before it took a pause reach the follower
with the pause, so a screen that shows "paused" shows the course the machine stopped at."""

from __future__ import annotations

from drivers.session import SessionState
from drivers.session.events import KnitProgress
from station.session_link import SessionLink

S = SessionState


class MachineAheadOfItsReports:
    """A session double: the machine has knitted courses 1-5; reports of 4 and 5 arrive only
    with the answer to the pause (as they do on a real link: they were on the wire)."""

    def __init__(self) -> None:
        self.state = S.KNITTING
        self.listeners = []

    def subscribe(self, fn) -> None:
        self.listeners.append(fn)

    def connect(self) -> None:
        """Connected from the start (nothing to do)."""

    def emit(self, course: int) -> None:
        for fn in self.listeners:
            fn(KnitProgress(time=0.0, name="p", course=course, courses=10, pass_=2 * course))

    def poll(self, seconds: float) -> None:
        """Nothing arrives between reports: they come with the pause's answer."""

    def pause(self) -> None:
        self.emit(4)
        self.emit(5)
        self.state = S.PAUSED

    def abort(self) -> None:
        self.state = S.READY


def test_a_pause_hands_over_the_courses_that_came_with_it() -> None:
    session = MachineAheadOfItsReports()
    link = SessionLink(session, port="double", simulated=True)  # type: ignore[arg-type]
    seen: list[tuple[int, str]] = []  # (course, machine state) as a status screen sees them
    asked = []
    after_pause: list[int] = []

    def on_course(course: int, courses: int) -> None:
        seen.append((course, session.state.value))

    def should_stop() -> bool:
        if not asked:
            asked.append(True)
            link.pause()
            # what the worker publishes right after the pause: the course must be current
            after_pause.append(len(seen))
            seen.append((seen[-1][0], session.state.value))
            return False
        return True  # then stop, as an abort does

    for course in (1, 2, 3):
        session.emit(course)
    try:
        link.follow("p", from_course=1, on_course=on_course, should_stop=should_stop)
    except Exception as exc:  # KnitStopped: the abort at the end
        assert getattr(exc, "course", None) == 5
    shown = after_pause[0]
    assert seen[shown] == (5, "paused"), seen  # the course it stopped at, not an older one
    assert all(course <= 5 for course, _ in seen[shown:]), seen  # and it does not move on
