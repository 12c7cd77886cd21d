"""Who holds the machine: one host at a time, the others may only ask for status.

A host takes the machine with its HELLO (``host_id`` names the computer, ``session`` the host
program's run, the same across its reconnects). The machine stays that host's while it talks
and for ``dead_after`` seconds after it last did (a pulled cable, a crashed worker): another
host's HELLO in that time gets a read-only connection — IDENT and STATUS_REPORT, and ``BUSY``
naming the holder for every other request. The same host computer (a restarted worker) gets the
machine back once the holder's connection is gone (while it is up, another session of that
computer is read-only too); ``TAKE_OVER`` in the HELLO takes it from a host that crashed; a
BYE gives it up. With a shared ``token`` (a machine listening beyond loopback) a HELLO without
it is refused.
"""

from __future__ import annotations

import hmac
import time
from collections.abc import Callable
from dataclasses import dataclass

from drivers.link import messages as m

#: Seconds of silence after which the holder is taken for gone (the host link's dead time).
DEAD_AFTER = 15.0


@dataclass
class Holder:
    host: str  # the HELLO's description (program, pid, computer)
    host_id: str
    session: int
    since: float  # wall-clock time the host took the machine
    heard: float  # monotonic time of its last message


class Ownership:
    def __init__(self, *, token: str = "", dead_after: float = DEAD_AFTER,
                 clock: Callable[[], float] = time.monotonic,
                 wall: Callable[[], float] = time.time):
        self.token = token
        self.dead_after = dead_after
        self.clock = clock
        self.wall = wall
        self.holder: Holder | None = None

    def authorised(self, hello: m.Hello) -> bool:
        """True unless the machine has a token and the HELLO does not carry it."""
        return not self.token or hmac.compare_digest(hello.token.encode(), self.token.encode())

    def same_session(self, hello: m.Hello) -> bool:
        h = self.holder
        return h is not None and h.host_id == _id(hello) and h.session == hello.session

    def claim(self, hello: m.Hello, *, live: bool) -> bool:
        """Give the machine to ``hello``'s host if it may have it; True when it holds it now.
        ``live``: the holder's connection is still up (then even another session of the same
        host computer is refused: a CLI must not take the machine from a running worker)."""
        h = self.holder
        now = self.clock()
        same_host = h is not None and h.host_id == _id(hello)
        free = (h is None or self.same_session(hello) or (same_host and not live)
                or now - h.heard > self.dead_after or hello.flags & m.HELLO_TAKE_OVER)
        if not free:
            return False
        if h is None or (h.host_id, h.session) != (_id(hello), hello.session):
            self.holder = Holder(hello.host, _id(hello), hello.session, self.wall(), now)
        else:
            h.heard = now
        return True

    def heard(self) -> None:
        """The holder sent something (it is alive)."""
        if self.holder is not None:
            self.holder.heard = self.clock()

    def release(self) -> None:
        self.holder = None

    def busy_text(self) -> str:
        h = self.holder
        if h is None:
            return "machine busy"
        since = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(h.since))
        silent = self.clock() - h.heard
        return (f"the machine is held by {h.host} (host {h.host_id}) since {since}, last heard "
                f"{silent:.0f} s ago; status is read-only from here; wait until it is done, or "
                f"pass --take-over if that host crashed (free after {self.dead_after:g} s of "
                "silence)")


def _id(hello: m.Hello) -> str:
    """A HELLO without a host id (protocol 1.0) is known by its description."""
    return hello.host_id or hello.host
