"""``SessionLink``: the worker's ``MachineLink`` over a real ``drivers.session.MachineSession``,
and ``open_machine(config)`` which builds one for the configured port.

Port ``sim`` (the default) starts the bundled simulator in this process (``SimulatedMachine``
behind a ``DeviceLoop``, reached through an in-memory transport): the same session, link
protocol, upload, verification and job control as a real machine, and the snapshot says
``simulated`` so the UI marks it. Any other port goes to ``drivers.session.open_port``.

Courses: the session's ``KnitProgress.course`` is the last completed course (1-based) and
``start(from_course=N)`` begins at course N (0 or 1 = the start); the worker uses the same.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from drivers.session import MachineSession, RetryPolicy, SessionState
from drivers.session.events import KnitProgress, SessionEvent
from drivers.session.records import MachineStatus
from planner.errors import MachineError
from planner.profile import MachineProfile, load_profile
from station.config import StationConfig
from station.machine_link import KnitStopped, LinkSnapshot

S = SessionState
IDLE_STATES = {S.IDLE, S.READY, S.FINISHED, S.FAULT}


class SessionLink:
    def __init__(self, session: MachineSession, *, port: str, simulated: bool,
                 on_close: Callable[[], None] | None = None):
        self.session = session
        self.port = port
        self.simulated = simulated
        self._on_close = on_close
        self._events: list[KnitProgress] = []
        # while ``follow`` runs: where its course events go (``pause``/``resume`` hand over
        # the events that came with the machine's answer, see ``_deliver``)
        self._on_course: Callable[[int, int], None] | None = None
        session.subscribe(self._on_event)
        session.connect()

    def _on_event(self, event: SessionEvent) -> None:
        if isinstance(event, KnitProgress):
            self._events.append(event)

    def snapshot(self) -> LinkSnapshot:
        info = self.session.info
        return LinkSnapshot(state=self.session.state.value, port=self.port,
                            simulated=self.simulated, model=info.model if info else "",
                            firmware=info.firmware if info else "",
                            counters=dict(self.session.stats()))

    def is_idle(self) -> bool:
        self.session.status()
        return self.session.state in IDLE_STATES

    def upload(self, name: str, data: bytes, on_progress: Callable[[int, int], None]) -> None:
        total = len(data)

        def progress(stage: str, fraction: float | None, message: str) -> None:
            on_progress(int(round((fraction or 0.0) * total)), total)

        self.session.upload(name, data, progress=progress)

    def machine_status(self) -> MachineStatus:
        return self.session.status()

    def start(self, name: str, *, from_course: int) -> None:
        self._events.clear()
        self.session.start(name, from_course=from_course)

    def follow(self, name: str, *, from_course: int, on_course: Callable[[int, int], None],
               should_stop: Callable[[], bool]) -> int:
        last = [max(from_course - 1, 0)]

        def deliver(course: int, courses: int) -> None:
            last[0] = course
            on_course(course, courses)

        if self.session.state not in (S.KNITTING, S.PAUSED, S.FINISHED, S.FAULT):
            self.session.status()  # re-attached after a restart: learn the machine's state
        self._on_course = deliver
        try:
            return self._follow(name, last, should_stop)
        finally:
            self._on_course = None

    def _follow(self, name: str, last: list[int], should_stop: Callable[[], bool]) -> int:
        while True:
            self._deliver()
            state = self.session.state
            if state in (S.FINISHED, S.FAULT):
                # returns the result, or raises JobFaultError (a MachineError with .course)
                return self.session.wait_finished(timeout=0).courses
            if state not in (S.KNITTING, S.PAUSED):
                raise MachineError(f"{name}: knitting ended unexpectedly, the machine is {state}"
                                   f" (last course {last[0]})")
            if should_stop():
                self.session.abort()
                self._deliver()  # courses the machine finished before it took the abort
                raise KnitStopped(f"{name}: stopped at course {last[0]}", course=last[0])
            self.session.poll(0.05)

    def _deliver(self) -> None:
        """Hand the course events received so far to the follower, in order."""
        while self._events and self._on_course is not None:
            ev = self._events.pop(0)
            self._on_course(ev.course, ev.courses)

    def pause(self) -> None:
        self.session.pause()
        # the courses the machine knitted before it took the pause came in ahead of its
        # answer: hand them over now, so whoever shows "paused" shows it at the right course
        # (not at an older one that then moves on while paused)
        self._deliver()

    def resume(self) -> None:
        self.session.resume()
        self._deliver()

    def close(self) -> None:
        try:
            self.session.close()
        finally:
            if self._on_close is not None:
                self._on_close()


def start_bundled_simulator(profile: MachineProfile, *, speed: float | None,
                            store: Path | None = None, faults=None):
    """A simulator in this process: returns ``(connect, stop)`` for a ``MachineSession``."""
    from simulators.device import DeviceLoop
    from simulators.machine import SimulatedMachine

    machine = SimulatedMachine(profile, store=store, speed=speed)
    device = DeviceLoop(machine, faults).start()
    return device.connect_in_process, device.stop


def open_machine(config: StationConfig, *, sim_store: Path | None = None,
                 sim_faults=None, retry: RetryPolicy | None = None) -> SessionLink:
    """Connect to the configured machine (``sim``: start the bundled simulator; ``drive://DIR``
    or ``folder://DIR``: a USB stick, ``station.stick.port.DrivePort``)."""
    from station.stick.port import DrivePort, is_drive_port

    if is_drive_port(config.machine_port):
        return DrivePort(config.machine_port)  # type: ignore[return-value]
    profile = load_profile(config.profile_path)
    if config.is_simulated:
        connect, stop = start_bundled_simulator(profile, speed=config.sim_speed or None,
                                                store=sim_store, faults=sim_faults)
        session = MachineSession(connect, port="sim (bundled simulator)", retry=retry)
        try:
            return SessionLink(session, port="sim (bundled simulator)", simulated=True,
                               on_close=stop)
        except BaseException:
            stop()
            raise
    from drivers.session import open_port

    session = MachineSession(open_port(config.machine_port), port=config.machine_port,
                             retry=retry)
    return SessionLink(session, port=config.machine_port, simulated=False)
