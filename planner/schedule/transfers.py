"""Transfer planning: move loops to new needles within the racking limit, ≤ max_stacked each.

A move takes the loops of one hook to another hook. Conventions of ``planner.knitout.program``:
at racking R the back needle ``b n`` faces ``f (n + R)``; a transfer needs an integer R.

* Across the beds (``f n`` -> ``b m``): one transfer at R = n - m if |R| <= limit, otherwise a
  shift along the source bed first, until the destination is within reach.
* Along one bed by d needles: through a holding needle on the other side (the facing slider if
  the profile has sliders, else a free hook of the other bed): ``f n`` -> hold at racking r1,
  hold -> ``f (n + d)`` at racking r2 with r2 - r1 = d (front) or r1 - r2 = d (back). One round
  trip moves |d| <= 2·limit needles; longer moves are cut into round trips.
* When that quick plan is blocked (no free holding needle, an occupied landing, a far cross),
  the loop is routed through free needles by a shortest-path search: fewest transfers first,
  then the gentlest racking (sum of R²).

``run_moves`` executes many moves together. Each round it asks every move for its next leg,
keeps the legs whose landing needle is free (or holds only loops meant to end there, for a
decrease's stack) and runs those sharing the most common racking (the current racking first)
as one transfer pass. When no leg can run: first one round in which loops may pass over other
loops' destinations (a cycle of such waits), then, in turn, a moving loop steps aside onto a
free needle or a loop that stays (beside a stuck one) steps aside and becomes a move back home;
each waits a round so the others pass. It never stacks more than ``max_stacked`` loops and
raises ``ScheduleError`` naming the row and the stuck loops when none of that untangles them
(a bounded number of tries and of rounds, so no hang even when loops keep making way for
each other in a circle).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

from planner.knitout.program import Needle
from planner.profile import MachineProfile
from planner.schedule.builder import Builder
from planner.schedule.errors import ScheduleError


@dataclass
class Leg:
    rack: int
    src: Needle
    dst: Needle
    to_hold: bool = False
    r2: int = 0  # racking of the return leg (to_hold only)
    land: Needle | None = None  # where the return leg lands (to_hold only)


@dataclass
class Move:
    src: Needle
    dst: Needle
    at: Needle
    steps: list[tuple[str, int]] = field(default_factory=list)  # ("shift", d) | ("cross", 0)
    parked: Leg | None = None  # the leg that parked the loop on a hold
    path: list[Leg] | None = None  # explicit legs, once the quick plan is blocked

    @property
    def done(self) -> bool:
        return (not self.steps and self.parked is None and not self.path
                and self.at == self.dst)


def cross_rack(a: Needle, b: Needle) -> int:
    """Racking that aligns a front and a back needle (either order)."""
    front, back = (a, b) if a.is_front else (b, a)
    return front.index - back.index


def _shift_racks(d: int, front: bool, limit: int) -> list[tuple[int, int]]:
    """(r1, r2) pairs that move a loop d needles along its bed, most balanced first."""
    out = []
    for r1 in range(-limit, limit + 1):
        r2 = d + r1 if front else r1 - d
        if abs(r2) <= limit:
            out.append((r1, r2))
    out.sort(key=lambda p: (max(abs(p[0]), abs(p[1])), abs(p[0]), -p[0]))
    return out


def _chunks(d: int, step: int) -> list[int]:
    n = -(-abs(d) // step)
    base, extra = divmod(abs(d), n)
    sign = 1 if d > 0 else -1
    return [sign * (base + (1 if i < extra else 0)) for i in range(n)]


def estimate_transfers(src: Needle, dst: Needle, limit: int) -> int:
    """Transfers the quick plan of ``MovePlanner`` spends on one move when nothing is in the
    way (a lower bound for a move the search must route): a cross is one, a shift along a bed
    is a round trip of two per ``2·limit`` needles, a cross beyond ``limit`` shifts first."""
    if src == dst:
        return 0
    if limit == 0:
        return 1 if src.bed != dst.bed and cross_rack(src, dst) == 0 else 1 << 20
    step = 2 * limit
    if src.bed != dst.bed:
        over = abs(cross_rack(src, dst)) - limit
        return 1 + (2 * -(-over // step) if over > 0 else 0)
    return 2 * -(-abs(dst.index - src.index) // step)


class MovePlanner:
    """Runs transfer moves on a builder; ``loops`` maps needle -> loops it holds (kept up to
    date, shared with the caller)."""

    def __init__(self, builder: Builder, profile: MachineProfile, loops: dict[Needle, int]):
        self.b = builder
        self.profile = profile
        self.limit = profile.rack_limit
        self.loops = loops
        self._reserved: set[Needle] = set()
        self._stepped_aside: Move | None = None
        self._nudges = 0

    def _plan(self, src: Needle, dst: Needle, where: str) -> Move:
        move = Move(src, dst, src)
        at = src.index
        if src.bed != dst.bed:
            if abs(cross_rack(src, dst)) > self.limit:
                # the destination's facing needle at the nearest allowed racking
                r = self.limit if cross_rack(src, dst) > 0 else -self.limit
                target = dst.index + r if src.bed == "f" else dst.index - r
                move.steps += [("shift", c) for c in self._chunks(target - at, src, where)]
            move.steps.append(("cross", 0))
        else:
            move.steps += [("shift", c) for c in self._chunks(dst.index - at, src, where)]
        return move

    def _chunks(self, d: int, src: Needle, where: str) -> list[int]:
        if d == 0:
            return []
        if self.limit == 0:
            raise ScheduleError(f"{where}: moving a loop from {src} by {d} needles needs "
                                "racking, and the machine profile's rack_limit is 0")
        return _chunks(d, 2 * self.limit)

    def run_moves(self, moves: list[tuple[Needle, Needle]], where: str,
                  stack_ok: set[Needle] = frozenset()) -> None:
        """Move the loops of each ``src`` hook to its ``dst`` hook. Sources are distinct;
        moves may share a destination, and may land on a loop that stays only if the
        destination is in ``stack_ok`` (a decrease)."""
        plan = [self._plan(s, d, where) for s, d in moves if s != d]
        pending = [m for m in plan if not m.done]
        escapes = 4 * len(pending)
        self._stepped_aside = None
        relaxed = False
        stalls = 0
        rounds = 0
        max_rounds = 40 * (len(pending) + 4) * (2 * self.limit + 1)  # loops that go round
        while pending:
            rounds += 1
            if rounds > max_rounds:
                raise self._deadlock(pending, where)
            # a loop on its way never stops on a needle another loop is meant to end on,
            # except for one round when that rule alone blocks every move (see below)
            self._reserved = set() if relaxed else {m.dst for m in pending}
            ready: dict[int, list[tuple[Move, Leg]]] = {}
            for m in pending:
                if m is self._stepped_aside and len(pending) > 1:
                    continue  # it made room: let the others through first
                leg = self._next_leg(m)
                if leg is None or (leg.dst != m.dst and (self.loops.get(leg.dst)
                                                         or leg.dst in self._reserved)):
                    self._replan(m)
                    leg = self._next_leg(m)
                if leg is not None:
                    ready.setdefault(leg.rack, []).append((m, leg))
            progressed = False
            order = sorted(ready, key=lambda r: (r != self.b.racking, -len(ready[r]), abs(r)))
            for rack in order:
                group = sorted(ready[rack], key=lambda ml: (ml[1].src.index, ml[1].src.bed))
                for m, leg in group:
                    if self._can_land(m, leg, plan, stack_ok):
                        self._do(m, leg, where)
                        progressed = True
                if progressed:
                    self._stepped_aside = None
                    relaxed = False
                    break
            if not progressed:
                escapes -= 1
                if not relaxed and escapes >= 0:
                    # a loop may need to pass over the destination of one it waits for (a
                    # cycle of reservations): lift them for a round before stepping aside
                    relaxed = True
                    continue
                relaxed = False
                if self._stepped_aside is not None:
                    self._stepped_aside = None  # making room did not help: let it move again
                    continue
                # stepping a moving loop aside and nudging a loop that stays take turns
                stalls += 1
                tries = (self._escape, self._nudge) if stalls % 2 else (self._nudge, self._escape)
                if escapes < 0 or not any(t(pending, plan, stack_ok) for t in tries):
                    raise self._deadlock(pending, where)
            pending = [m for m in plan if not m.done]

    def _deadlock(self, pending: list[Move], where: str) -> ScheduleError:
        stuck = ", ".join(f"{m.at}->{m.dst}" for m in pending[:6])
        kit = "with" if self.profile.sliders else "without"
        cure = "a larger rack_limit" if self.profile.sliders else "sliders or a larger rack_limit"
        return ScheduleError(
            f"{where}: the transfers of this course block each other ({stuck}; "
            f"{len(pending)} loops still to move) at rack_limit {self.limit} {kit} sliders, "
            f"and stepping loops aside onto free needles did not untangle them; this course "
            f"needs {cure}")

    def _nudge(self, pending: list[Move], plan: list[Move], stack_ok: set[Needle]) -> bool:
        """Break a deadlock that no moving loop can: a loop that stays, on a needle a stuck
        loop needs to pass through, steps onto a free needle and becomes a move back home."""
        wanted = {m.dst for m in pending}
        busy = {m.at for m in pending} | set(stack_ok)
        options: list[tuple[Needle, Needle, int]] = []
        for m in pending:
            front = m.at.is_front
            for r in sorted(range(-self.limit, self.limit + 1), key=abs):
                idx = m.at.index - r if front else m.at.index + r
                blocker = Needle("b" if front else "f", idx)
                if not self.loops.get(blocker) or blocker in busy:
                    continue
                for r2 in sorted(range(-self.limit, self.limit + 1), key=abs):
                    j = idx - r2 if blocker.is_front else idx + r2
                    free = Needle("b" if blocker.is_front else "f", j)
                    if (1 <= j <= self.profile.needles and not self.loops.get(free)
                            and free not in wanted and free != m.at):
                        options.append((blocker, free, r2))
                        break
        if not options:
            return False
        # each nudge of one deadlock tries the next blocker, so a useless one is not repeated
        blocker, free, r2 = options[self._nudges % len(options)]
        self._nudges += 1
        home = Move(blocker, blocker, blocker)
        home.path = [Leg(r2, blocker, free)]
        self._do(home, home.path[0], "escape")
        plan.append(home)
        pending.append(home)
        self._stepped_aside = home  # it waits until the others pass
        return True

    def _escape(self, pending: list[Move], plan: list[Move] | None = None,
                stack_ok: set[Needle] | None = None) -> bool:
        """Break a deadlock: step a loop that sits where another must go onto any free
        needle it can reach (not a destination), then route everything again."""
        wanted = {m.dst for m in pending}
        order = sorted(pending, key=lambda m: m.at not in wanted)
        for m in order:
            front = m.at.is_front
            others = [o for o in pending if o is not m]
            best = None
            for r in range(-self.limit, self.limit + 1):
                idx = m.at.index - r if front else m.at.index + r
                if not 1 <= idx <= self.profile.needles:
                    continue
                nxt = Needle("b" if front else "f", idx)
                if self.loops.get(nxt) or nxt in wanted:
                    continue
                # step aside away from the paths of the others (from their loop to its end)
                clear = min((0 if min(o.at.index, o.dst.index) <= idx <= max(o.at.index,
                                                                               o.dst.index)
                             else min(abs(idx - o.at.index), abs(idx - o.dst.index))
                             for o in others), default=0)
                key = (clear, -abs(r))
                if best is None or key > best[0]:
                    best = (key, r, nxt)
            if best is not None:
                _, r, nxt = best
                m.steps, m.parked, m.path = [], None, [Leg(r, m.at, nxt)]
                self._do(m, m.path[0], "escape")
                self._stepped_aside = m
                return True
        return False

    def _replan(self, m: Move) -> None:
        """Route the loop through free needles (fewest transfers, then gentlest racking)."""
        path = self._route(m.at, m.dst)
        if path is not None:
            m.steps, m.parked, m.path = [], None, path

    def _route(self, src: Needle, dst: Needle) -> list[Leg] | None:
        lim = self.limit
        lo = max(1, min(src.index, dst.index) - 2 * lim - 4)
        hi = min(self.profile.needles, max(src.index, dst.index) + 2 * lim + 4)
        sliders = self.profile.sliders
        # hooks are (bed, index) pairs here: the search visits thousands, Needle is slower
        busy = {(n.bed, n.index) for n, c in self.loops.items() if c and lo <= n.index <= hi}
        busy |= {(n.bed, n.index) for n in self._reserved if lo <= n.index <= hi}
        start, goal = (src.bed, src.index), (dst.bed, dst.index)
        busy.discard(goal)
        best: dict[tuple[str, int], int] = {start: 0}
        prev: dict[tuple[str, int], tuple[tuple[str, int], int]] = {}
        heap = [(0, 0, start)]
        tick = 0
        while heap:
            cost, _, at = heapq.heappop(heap)
            if at == goal:
                break
            if cost > best.get(at, cost):
                continue
            bed, index = at
            front = bed[0] == "f"
            beds = ("b", "bs") if front else ("f", "fs")
            if len(bed) == 2:  # a slider: back to the other bed's needles
                beds = beds[:1]
            elif not sliders:
                beds = beds[:1]
            for r in range(-lim, lim + 1):
                idx = index - r if front else index + r
                if not lo <= idx <= hi:
                    continue
                c = cost + 1000 + r * r
                for nb in beds:
                    nxt = (nb, idx)
                    if nxt in busy:
                        continue
                    if c < best.get(nxt, 1 << 60):
                        best[nxt] = c
                        prev[nxt] = (at, r)
                        tick += 1
                        heapq.heappush(heap, (c, tick, nxt))
        if goal not in prev:
            return None
        legs: list[Leg] = []
        at = goal
        while at != start:
            p, r = prev[at]
            legs.append(Leg(r, Needle(*p), Needle(*at)))
            at = p
        return legs[::-1]

    def _next_leg(self, m: Move) -> Leg | None:
        if m.path:
            return m.path[0]
        if m.parked is not None:
            p = m.parked
            return Leg(p.r2, p.dst, p.land)
        if not m.steps:
            return None
        kind, d = m.steps[0]
        if kind == "cross":
            return Leg(cross_rack(m.at, m.dst), m.at, m.dst)
        land = Needle(m.at.bed, m.at.index + d)
        sliders = self.profile.sliders
        for r1, r2 in _shift_racks(d, m.at.bed == "f", self.limit):
            if m.at.bed == "f":
                hold = Needle("bs" if sliders else "b", m.at.index - r1)
            else:
                hold = Needle("fs" if sliders else "f", m.at.index + r1)
            if (1 <= hold.index <= self.profile.needles and not self.loops.get(hold)
                    and hold not in self._reserved):
                return Leg(r1, m.at, hold, True, r2, land)
        return None

    def _can_land(self, m: Move, leg: Leg, plan: list[Move], stack_ok: set[Needle]) -> bool:
        here = self.loops.get(leg.dst, 0)
        if leg.dst != m.dst and leg.dst in self._reserved:
            return False
        if here == 0:
            return True
        if leg.to_hold or leg.dst != m.dst or leg.dst.is_slider:
            return False  # holds and intermediate needles must be empty
        arrived = sum(1 for o in plan if o is not m and o.at == leg.dst and o.done)
        waiting = any(o.at == leg.dst and not o.done for o in plan if o is not m)
        if waiting:
            return False  # a loop that still has to leave
        if here > arrived and leg.dst not in stack_ok:
            return False
        return here + self.loops.get(leg.src, 0) <= self.profile.max_stacked

    def _do(self, m: Move, leg: Leg, where: str) -> None:
        self.b.rack(leg.rack)
        self.b.xfer(leg.src, leg.dst)
        n = self.loops.pop(leg.src, 0)
        self.loops[leg.dst] = self.loops.get(leg.dst, 0) + n
        if self.loops[leg.dst] > self.profile.max_stacked:
            raise ScheduleError(f"{where}: {self.loops[leg.dst]} loops would stack on "
                                f"{leg.dst} (max_stacked {self.profile.max_stacked})")
        if m.path:
            m.path.pop(0)
        elif leg.to_hold:
            m.steps.pop(0)
            m.parked = leg
        elif m.parked is not None:
            m.parked = None
        else:
            m.steps.pop(0)
        m.at = leg.dst
