"""Knit graph + machine profile -> knitout program: the row-by-row scheduler.

What one knit-graph node becomes (agreed with the planner, as in AutoKnit): **one stitch wide
and two machine courses tall**. The planner's course height is the knit-graph row spacing, and
a row of loops one course tall is half as tall as it is wide on a half-gauge V-bed, so each
node is knit twice: course 1 pulls the node's first loop through the loops of its wale parents
(two stacked loops for a decrease; a tuck on an empty needle for a cast-on node), course 2
pulls its second loop through the first. An increase's course 2 is a ``split`` at racking 0:
the new loop stays, the first loop moves to the free facing hook and later feeds the second
child. So node ``v`` owns loops ``v/1`` and ``v/2``, and each wale link ``u -> v`` is ``v/1``
pulled through a loop of ``u``. Every node stitch is tagged ``n<v>/<course>`` in the knitout.

Machine state between rows: live loops ("tokens", one per wale link still to knit, or per top
node) grouped in cycles (tubes) in yarn order, each laid on the beds by
``planner.schedule.layout``. For each row, in the order of ``planner.schedule.rows``:

1. build the cycle the row leaves: a closed row replaces its parents' loops (a whole tube, or
   one branch of a tube that splits, or two tubes that merge); a short row (open chain)
   replaces an arc of its tube (or, across a split's crotch, several arcs it visits in turn;
   where two of those lie so far apart that the yarn would float longer than the limit, the
   far arc's nodes move next to the others in the cycle, ``planner.schedule.gaps``);
   a short row over arcs of two or three tubes merges them into one cycle where it joins them
   (each tube cut where the row enters or leaves it), and a tube it takes whole (a lone node
   cast on by itself to start a wale) joins the row where the row reaches its loops;
   nodes without wale parents are cast on where they are (tucks on empty needles): a whole
   row as a tube or a sheet, or single nodes where the planner starts a wale;
2. lay that cycle out near the present loops and move every loop that must move (decreases
   stack here) with ``planner.schedule.transfers``, within the racking limit; where a branch
   leaves a tube, what is left of the tube is laid out too, before the row's cycle or after
   it, whichever order the quick transfer plan (``transfers.estimate_transfers``) says costs
   less: usually the loops left behind stay and the branch moves aside. The whole graph is
   scheduled with the plain layouts and with the weighed ones (``layout_cycle``'s
   ``weigh_splits``), and the weighed program is kept when it takes no more passes and no
   more transfers (it keeps more loops in place, but its transfers may block each other at a
   small racking limit, or take a pass more);
3. knit course 1 and course 2: round in a spiral for a closed row; there and back for a short
   row with a tuck (or a miss where a tuck would overfill a needle) on the next needle at each
   turn so no hole opens;
4. a tube whose loops all belong to top nodes is finished (``planner.schedule.finish``): a
   chain bind-off by default (a cap's small top closes), or waste yarn then drop.

Yarns: the main carrier is the profile's first, brought in with ``inhook`` for each yarn of the
yarn order (and again when a row starts more than ``MAX_FLOAT`` needles from the yarn, or from
the yarn's last loop still held, e.g. a short row on the far side of the tube, so no long float
forms), taken out with ``outhook``. The yarn inserting hook (``MachineProfile.hook_side``)
holds a new yarn's end beyond its first stitch, so a fresh yarn starts where its first pass
runs away from the hook (``_courses``; a first loop made toward it is turned by the builder)
and ``releasehook`` comes when that pass ends (always before a transfer). A carrier's yarn is
one strand across ``outhook`` and ``inhook`` (as on the bed and the peer model), so a fresh
yarn comes in on the first main carrier with no held loop more than ``max_float`` needles from
where it starts (``_pick_carrier``). The waste yarn, for the waste finish, is the last carrier.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from planner.knitgraph.graph import NONE, KnitGraph
from planner.knitout.bed import count_passes
from planner.knitout.program import Needle, Program
from planner.params import FINISHES  # noqa: F401  (defined there: the CLI reads it cheaply)
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress
from planner.schedule.builder import Builder, node_tag
from planner.schedule.errors import ScheduleError
from planner.schedule.finish import bind_off, waste_and_drop
from planner.schedule.gaps import gap_lengths, long_gaps, merge_groups
from planner.schedule.layout import is_laid_out, layout_cycle
from planner.schedule.needles import Home, home_of, needle_of, park_of
from planner.schedule.rows import RowStep, node_degrees, row_infos, yarn_order
from planner.schedule.transfers import MovePlanner, estimate_transfers

#: needles the yarn may float to a row's first stitch (farther: a new yarn starts), and inside
#: a short row beyond the half-gauge step of 2 (farther: ``_close_gaps`` brings the loops nearer)
MAX_FLOAT = 16


@dataclass
class ScheduleResult:
    """A scheduled program and its figures."""

    program: Program
    nodes: int
    stitches: int  # knit, tuck and split operations (cast-on and finish included)
    passes: int  # carriage passes (``planner.knitout.bed.count_passes``)
    transfers: int  # xfer operations
    max_rack: int  # largest |racking| used
    seconds: float  # wall time of the scheduling
    rows: int
    yarns: int  # yarns brought in (main and waste)
    max_float: int  # longest stretch of needles a yarn crossed without a stitch
    finish: str
    node_ops: dict[int, tuple[int, int]] = field(default_factory=dict)  # node -> (op1, op2)

    def figures(self) -> dict:
        return {"nodes": self.nodes, "stitches": self.stitches, "passes": self.passes,
                "transfers": self.transfers, "max_rack": self.max_rack,
                "seconds": round(self.seconds, 4), "rows": self.rows, "yarns": self.yarns,
                "max_float": self.max_float, "finish": self.finish}


@dataclass
class Token:
    owner: int  # node whose loop this is
    child: int  # node that will knit through it (NONE for a top node)
    needle: Needle
    tucks: int = 0  # turn tucks riding on the same needle


@dataclass
class _Placement:
    """Where a row's cycle goes: the quick plan's transfer estimate, the needle of each slot,
    the needles of each remainder's loops (what a split leaves of its tubes)."""

    cost: int
    targets: list[Needle]
    rest: list[list[Needle]]


@dataclass
class _Yarn:
    carrier: str | None = None  # None: no yarn in
    last: int = NONE  # last node knit
    forward: bool = True  # travelling in cycle order
    needle: Needle | None = None


def schedule_knitgraph(graph: KnitGraph, profile: MachineProfile, *, finish: str = "bind-off",
                       progress: Progress = no_progress) -> ScheduleResult:
    """Schedule ``graph`` for ``profile``; raises ``ScheduleError`` naming the row that cannot
    be knit (helix, too wide, racking, unsupported structure)."""
    if finish not in FINISHES:
        raise ScheduleError(f"unknown finish {finish!r}; choose one of {', '.join(FINISHES)}")
    t0 = time.perf_counter()
    # both layout policies (see ``layout_cycle``'s ``weigh_splits``); the weighed program is
    # kept only when it takes no more passes and no more transfers than the plain one
    s = _Scheduler(graph, profile, finish, progress, weigh_splits=False)
    try:
        s.run()
    except ScheduleError as exc:
        plain_error: ScheduleError | None = exc
    else:
        plain_error = None
    if s.weighing_differs:  # else every layout is the same: the weighed run is this one
        w = _Scheduler(graph, profile, finish, no_progress, weigh_splits=True)
        try:
            w.run()
        except ScheduleError:
            pass  # the weighed layouts jammed: the plain program (or its error) stands
        else:
            (wp, wx), (sp, sx) = _figures(w), _figures(s)
            if plain_error is not None or (wp <= sp and wx <= sx):
                s, plain_error = w, None
    if plain_error is not None:
        raise plain_error
    seconds = time.perf_counter() - t0
    b = s.b
    return ScheduleResult(b.program, graph.n, b.stitches, count_passes(b.program.instructions),
                          b.transfers, b.max_rack, seconds, len(s.infos), s.yarns,
                          max(0, b.max_float), finish, s.node_ops)


def _figures(s: _Scheduler) -> tuple[int, int]:
    return count_passes(s.b.program.instructions), s.b.transfers


class _Scheduler:
    def __init__(self, graph: KnitGraph, profile: MachineProfile, finish: str,
                 progress: Progress, *, weigh_splits: bool):
        self.weigh_splits = weigh_splits
        self.weighing_differs = False  # a plain layout the weighed policy would change
        self.g = graph
        self.profile = profile
        self.finish = finish
        self.progress = progress
        if finish == "waste" and len(profile.carriers) < 2:
            raise ScheduleError("the waste-yarn finish needs a second carrier; the profile has "
                                "only one")
        self.main = profile.carriers[0]
        self.waste = profile.carriers[-1] if finish == "waste" else None
        self.b = Builder(profile, main=self.main, waste=self.waste)
        self.infos, self.row_of = row_infos(graph)
        self.parents, self.children = node_degrees(graph)
        self.tokens: dict[int, Token] = {}
        self.cycles: dict[int, list[int]] = {}
        self.cyc_of: dict[int, int] = {}
        self.by_child: dict[int, list[int]] = {}
        self.loops: dict[Needle, int] = {}
        self.mover = MovePlanner(self.b, profile, self.loops)
        self.yarn = _Yarn()
        self.yarns = 0
        self.node_ops: dict[int, tuple[int, int]] = {}
        self._next = 0

    # -- bookkeeping -------------------------------------------------------------------------
    def _new_id(self) -> int:
        self._next += 1
        return self._next

    def _add_cycle(self, toks: list[int]) -> int:
        cid = self._new_id()
        self.cycles[cid] = toks
        for t in toks:
            self.cyc_of[t] = cid
        return cid

    def _drop_cycle(self, cid: int) -> None:
        for t in self.cycles.pop(cid):
            self.cyc_of.pop(t, None)

    # -- main loop ---------------------------------------------------------------------------
    def run(self) -> None:
        order = yarn_order(self.infos, self.g)
        self.progress("schedule", 0.0, f"{self.g.n} nodes in {len(order)} rows")
        for k in range(len(order)):
            if order[k].deferred and (k == 0 or not order[k - 1].deferred):
                order[k:] = self._nearest_first(order[k:])
            step = order[k]
            if step.new_yarn or self.yarn.carrier is None:
                self._end_yarn()
                self._start_yarn(self.main)
            self._row(step.row)
            if k % max(1, len(order) // 10) == 0:
                self.progress("schedule", (k + 1) / len(order), f"row {k + 1} of {len(order)}")
        self._end_yarn()
        for cid in list(self.cycles):
            if all(self.tokens[t].child == NONE for t in self.cycles[cid]):
                self._finish_cycle(cid)
        if self.cycles:
            left = sum(len(c) for c in self.cycles.values())
            raise ScheduleError(f"{left} loops are still live after the last row: their wale "
                                "children were never knit (the graph is not connected upward)")
        self.progress("schedule", 1.0, f"{len(self.b.program.instructions)} instructions")

    def _nearest_first(self, steps: list[RowStep]) -> list[RowStep]:
        """The leading run of deferred small rows in the order the yarn meets them: each
        time the one whose parent loops are nearest the yarn (rows cast on from nothing last:
        they join their child row where it reaches them), so the yarn goes from one to the
        next instead of being cut for each. A row waits for its deferred parent rows."""
        run = 0
        while run < len(steps) and steps[run].deferred:
            run += 1
        left = [s.row for s in steps[:run]]
        at = self.yarn.needle
        out: list[RowStep] = []
        while left:
            free = [r for r in left if not self.infos[r].parents & set(left)]
            r = min(free, key=lambda r: (self._distance(r, at), left.index(r)))
            left.remove(r)
            out.append(RowStep(r, steps[0].new_yarn if not out else False, deferred=True))
            at = next(reversed(self._parent_needles(r)), at)
        return out + steps[run:]

    def _parent_needles(self, r: int) -> list[Needle]:
        return [self.tokens[t].needle for v in self.infos[r].nodes
                for t in self.by_child.get(v, [])]

    def _distance(self, r: int, at: Needle | None) -> float:
        """Needles from ``at`` to the nearest parent loop of row ``r`` (inf: it has none)."""
        needles = self._parent_needles(r)
        if not needles:
            return float("inf")
        return 0.0 if at is None else min(abs(n.index - at.index) for n in needles)

    def _start_yarn(self, carrier: str) -> None:
        self.b.inhook(carrier)
        self.yarn = _Yarn(carrier)
        self.yarns += 1

    def _pick_carrier(self, first: list[Needle], where: str) -> str:
        """The carrier a fresh yarn comes in on: the main one, or, where that carrier's yarn
        still holds a loop too far from the first stitches (each carrier's yarn is one strand,
        see ``planner.knitout.bed``), the first main-yarn carrier that is near enough."""
        assert self.yarn.carrier is not None
        mains = tuple(c for c in self.profile.carriers if c != self.waste)
        ok = [c for c in mains
              if all(self.b.float_from_held(c, n) <= self.profile.max_float for n in first)]
        if not ok:
            raise ScheduleError(f"{where}: every carrier's yarn holds a loop more than "
                                f"{self.profile.max_float} needles (the profile's max_float) "
                                f"from {first[0]}, where a new yarn must start; raise max_float "
                                "or add carriers to the profile")
        if ok[0] != self.yarn.carrier:
            self.b.switch_pending(ok[0])
            self.yarn.carrier = ok[0]
        return ok[0]

    def _end_yarn(self) -> None:
        if self.yarn.carrier is not None:
            self.b.outhook(self.yarn.carrier)
            self.yarn = _Yarn()

    # -- one row -----------------------------------------------------------------------------
    def _row(self, r: int) -> None:
        info = self.infos[r]
        where = f"knit-graph row {r}"
        nodes = info.nodes
        ptoks = {v: self.by_child.get(v, []) for v in nodes}
        for v in nodes:
            if len(ptoks[v]) != len(self.parents[v]):
                raise ScheduleError(f"{where}: node {v} has {len(self.parents[v])} wale parents "
                                    f"but {len(ptoks[v])} of their loops are live")
        with_parents = [v for v in nodes if self.parents[v]]
        remainders: list[list[int]] = []
        arc: list[int] = list(range(len(nodes)))  # post-cycle slots of the row's nodes
        if not with_parents:
            # a cast-on: a tube when the row is closed, a sheet (or a lone node) when open
            post: list[tuple[str, int]] = [("n", v) for v in nodes]
        else:
            # nodes without wale parents in a row that has them are cast on in place (a tuck
            # on an empty needle) as the row passes: the planner makes them where a wale starts
            consumed = {t for v in with_parents for t in ptoks[v]}
            cids = sorted({self.cyc_of[t] for t in consumed})
            if info.closed:
                post = [("n", v) for v in self._orient_closed(nodes, ptoks)]
                for cid in cids:
                    rest = self._rest(self.cycles[cid], consumed)
                    if rest:
                        remainders.append(rest)
            else:
                post, arc = self._open_post([self.cycles[cid] for cid in cids], consumed,
                                            nodes, ptoks, where)
            for cid in cids:
                self._drop_cycle(cid)
        if not info.closed and with_parents:
            post, placement = self._close_gaps(r, post, ptoks, where)
            arc = [i for i, (kind, _) in enumerate(post) if kind == "n"]
        else:
            placement = self._placement(post, remainders, ptoks, where)
        self._move_to(r, post, remainders, ptoks, placement, where)
        targets = placement.targets
        self._knit(r, post, arc, targets, info.closed, bool(with_parents))
        # the row's cycle now holds its nodes' loops
        toks: list[int] = []
        for (kind, x), n in zip(post, targets, strict=True):
            toks.extend(self._emit_tokens(x, n) if kind == "n" else [x])
        cid = self._add_cycle(toks)
        self._maybe_finish([cid] + [self.cyc_of[rest[0]] for rest in remainders])

    def _rest(self, cyc: list[int], consumed: set[int]) -> list[int]:
        """Tokens of a tube the row does not take, in cyclic order from the start of a run."""
        m = len(cyc)
        keep = [t not in consumed for t in cyc]
        if not any(keep):
            return []
        start = next((i for i in range(m) if keep[i] and not keep[i - 1]), 0)
        return [cyc[(start + i) % m] for i in range(m) if keep[(start + i) % m]]

    def _orient_closed(self, nodes: list[int], ptoks: dict[int, list[int]]) -> list[int]:
        """The row's nodes in the direction its parents' loops run round their tube."""
        votes = 0
        where: dict[int, int] = {}  # token -> index in its cycle
        for cid in {self.cyc_of[t] for v in nodes for t in ptoks[v]}:
            where.update((t, i) for i, t in enumerate(self.cycles[cid]))
        held = [v for v in nodes if ptoks[v]]  # cast-on nodes carry no direction
        for a, b in zip(held, held[1:] + held[:1], strict=True):
            ta, tb = ptoks[a][-1], ptoks[b][0]
            ca, cb = self.cyc_of[ta], self.cyc_of[tb]
            if ca != cb:
                continue
            m = len(self.cycles[ca])
            d = (where[tb] - where[ta]) % m if m > 1 else 0
            if d == 0:
                continue
            votes += 1 if d <= m // 2 else -1
        return nodes if votes >= 0 else nodes[::-1]

    def _open_post(self, cycs: list[list[int]], consumed: set[int], nodes: list[int],
                   ptoks: dict[int, list[int]], where: str
                   ) -> tuple[list[tuple[str, int]], list[int]]:
        """The cycle the short row leaves: its tube's cycle with the row's nodes in place of
        their parents' loops, and the slots of the row.

        The parent loops are usually one stretch of one tube; at a split the planner may run a
        short row across the crotch, over several stretches (the yarn then floats from one
        stretch to the next, unless that float is too long: ``_close_gaps``). A cycle the row
        takes whole (a lone node the planner started a wale at, cast on by itself) has no
        place of its own: its loops join the row where the row reaches them, like cast-on
        nodes. A row that takes part of two tubes joins them:
        the tubes are walked one after the other, each cut where the row enters or leaves it,
        so the rows' stretches meet and the row's cycle is the two tubes merged there. The walk
        starts where the row's order agrees best with its parents' order (fewest inversions,
        then fewest stretches); wales that still cross are kept (the transfers move the loops
        past each other)."""
        part = [c for c in cycs if not all(t in consumed for t in c)]
        if len(part) > 3:
            raise ScheduleError(f"{where}: a short row takes loops from {len(part)} tubes that "
                                "go on beside it; the scheduler joins at most three: knit the "
                                "row in the round or split it into one short row per tube")
        if not part:
            part = [max(cycs, key=len)]  # every cycle is taken whole: walk the longest
        walks: list[list[int]] = []
        for combo in _product([_cuts(c, consumed) if len(part) > 1 else [c] for c in part]):
            walks.append([t for w in combo for t in w])
        in_walk = set(walks[0])
        held = [v for v in nodes if any(t in in_walk for t in ptoks[v])]

        def first(v: int) -> int:
            return next(t for t in ptoks[v] if t in in_walk)

        best: tuple[int, int, int, int, bool] | None = None  # (inv, stretches, walk, s0, fwd)
        for wi, cyc in enumerate(walks):
            m = len(cyc)
            inside = [t in consumed for t in cyc]
            starts = [i for i in range(m) if inside[i] and not inside[i - 1]] or list(range(m))
            stretches = max(1, sum(1 for i in range(m) if inside[i] and (i == 0
                                                                         or not inside[i - 1])))
            for s0 in starts:  # the walk starts at the stretch the row starts (or ends) on
                pos = {cyc[(s0 + i) % m]: i for i in range(m)}
                order = [pos[first(v)] for v in held]
                for fwd in (True, False):
                    seq = order if fwd else order[::-1]
                    inv = sum(1 for x, y in zip(seq, seq[1:], strict=False) if y < x)
                    if best is None or (inv, stretches) < best[:2]:
                        best = (inv, stretches, wi, s0, fwd)
        assert best is not None
        _, _, wi, s0, forward = best
        cyc = walks[wi]
        m = len(cyc)
        walk = [cyc[(s0 + i) % m] for i in range(m)]
        ordered = nodes if forward else nodes[::-1]
        # wales that cross (a node left of a neighbour whose parent is on its left) are kept:
        # the node joins the stretch reached so far and the transfers cross the loops over
        stretch: dict[int, int] = {}  # consumed token -> index of its stretch along the walk
        k = -1
        for i, t in enumerate(walk):
            if t in consumed:
                if i == 0 or walk[i - 1] not in consumed:
                    k += 1
                stretch[t] = k
        group: dict[int, int] = {}  # node -> stretch it replaces (cast-on nodes join the last)
        last = -1
        for v in ordered:
            if v in held:
                last = max(last, stretch[first(v)])
            group[v] = max(last, 0)
        post: list[tuple[str, int]] = []
        for i, t in enumerate(walk):
            if t not in consumed:
                post.append(("t", t))
            elif i == 0 or walk[i - 1] not in consumed:
                post += [("n", v) for v in ordered if group[v] == stretch[t]]
        arc = [i for i, (kind, _) in enumerate(post) if kind == "n"]
        return post, arc


    # -- layout and transfers ----------------------------------------------------------------
    def _desired(self, kind: str, x: int, ptoks: dict[int, list[int]]) -> list[Home]:
        if kind == "t":
            return [home_of(self.tokens[x].needle)]
        return [home_of(self.tokens[t].needle) for t in ptoks[x]]

    def _blocked(self, exclude: set[int]) -> set[Home]:
        return {home_of(t.needle) for tid, t in self.tokens.items() if tid not in exclude}

    def _anchor(self, exclude: set[int], width: int) -> int:
        others = [home_of(t.needle)[1] for tid, t in self.tokens.items() if tid not in exclude]
        if not others:
            return self.profile.needles // 4
        return max(others) + 2 + (width + 3) // 4

    def _placement(self, post: list[tuple[str, int]], remainders: list[list[int]],
                   ptoks: dict[int, list[int]], where: str) -> _Placement:
        """Where the row's cycle (and what is left of split tubes) is laid out; nothing is
        moved yet (``_move_to`` does it), so a short row can try layouts (``_close_gaps``)."""
        desired = [self._desired(kind, x, ptoks) for kind, x in post]
        if not remainders and all(len(d) == 1 for d in desired):
            homes = [d[0] for d in desired]
            if is_laid_out(homes):
                return _Placement(0, [needle_of(*h) for h in homes], [])  # most rows
        involved = {t for kind, x in post for t in ([x] if kind == "t" else ptoks[x])}
        involved |= {t for rest in remainders for t in rest}
        for kind, x in post:
            if kind == "n" and len(ptoks[x]) > self.profile.max_stacked:
                raise ScheduleError(
                    f"{where}: node {x} is a decrease (its {len(ptoks[x])} parent loops "
                    f"stack on one needle) but the profile's max_stacked is "
                    f"{self.profile.max_stacked}")
        # the row's cycle laid out first (it keeps its parents' needles, a remainder moves
        # aside) or the remainders first (the loops a branch leaves behind stay, the branch
        # moves aside): whichever the quick plan says costs fewer transfers
        options = []
        failed: ScheduleError | None = None
        for first in ((False, True) if remainders else (False,)):
            try:
                options.append(self._plan_layout(post, remainders, ptoks, involved, first,
                                                 where))
            except ScheduleError as exc:  # no room in this order: the other may have it
                failed = failed or exc
        if not options:
            assert failed is not None
            raise failed
        cost, post_homes, rest_homes = min(options, key=lambda o: o[0])
        return _Placement(cost, [needle_of(*h) for h in post_homes],
                          [[needle_of(*h) for h in homes] for homes in rest_homes])

    def _move_to(self, r: int, post: list[tuple[str, int]], remainders: list[list[int]],
                 ptoks: dict[int, list[int]], placement: _Placement, where: str) -> None:
        """Move every loop of the row's cycle and of the remainders to its ``placement``."""
        targets = placement.targets
        moves: list[tuple[Needle, Needle]] = []
        stack_ok: set[Needle] = set()
        for (kind, x), dst in zip(post, targets, strict=True):
            for t in ([x] if kind == "t" else ptoks[x]):
                moves.append((self.tokens[t].needle, dst))
            if kind == "n" and len(ptoks[x]) > 1:
                stack_ok.add(dst)
        remainder_targets: list[tuple[int, Needle]] = []
        for rest, needles in zip(remainders, placement.rest, strict=True):
            for t, dst in zip(rest, needles, strict=True):
                moves.append((self.tokens[t].needle, dst))
                remainder_targets.append((t, dst))
        if any(s != d for s, d in moves):
            self.b.comment(f"row {r}: transfers for the new layout")
        self.mover.run_moves(moves, where, stack_ok)
        for (kind, x), dst in zip(post, targets, strict=True):
            for t in ([x] if kind == "t" else ptoks[x]):
                self.tokens[t].needle = dst
        for t, dst in remainder_targets:
            self.tokens[t].needle = dst
        for rest in remainders:
            self._add_cycle(rest)

    def _close_gaps(self, r: int, post: list[tuple[str, int]], ptoks: dict[int, list[int]],
                    where: str) -> tuple[list[tuple[str, int]], _Placement]:
        """A short row's cycle and its placement with no float inside the row longer than the
        limits: where the row's stitches lie farther apart (``planner.schedule.gaps``), one
        group of them moves next to the other in the cycle, so the layout brings its loops
        there by transfers before the row is knit (as a decrease brings loops together). Each
        time the merge that leaves the fewest long gaps, then the fewest transfers of the
        quick plan, is taken. The limit is the tighter of ``MAX_FLOAT`` needles beyond the
        half-gauge step of 2 (the measure of ``ScheduleResult.max_float``) and the profile's
        ``max_float`` slots (the virtual bed's and the peer's), so a row within both is left
        as it is."""
        limit = min(MAX_FLOAT + 2, self.profile.max_float)
        placement = self._placement(post, [], ptoks, where)
        gaps = long_gaps(post, placement.targets, limit)
        widest = max(gap_lengths(post, placement.targets), default=0)
        if gaps:
            self.b.comment(f"row {r}: stitches {widest} needles apart brought together (no "
                           "long float inside the short row)")
        while gaps:
            best: tuple[tuple[int, int], list[tuple[str, int]], _Placement] | None = None
            failed: ScheduleError | None = None
            for g in gaps:
                for forward in (True, False):
                    cand = merge_groups(post, g, forward)
                    try:
                        p = self._placement(cand, [], ptoks, where)
                    except ScheduleError as exc:  # no room for that layout: try the others
                        failed = failed or exc
                        continue
                    key = (len(long_gaps(cand, p.targets, limit)), p.cost)
                    if best is None or key < best[0]:
                        best = (key, cand, p)
            if best is None:
                assert failed is not None
                raise failed
            _, post, placement = best
            gaps = long_gaps(post, placement.targets, limit)
        return post, placement

    def _plan_layout(self, post: list[tuple[str, int]], remainders: list[list[int]],
                     ptoks: dict[int, list[int]], involved: set[int], rest_first: bool,
                     where: str) -> tuple[int, list[Home], list[list[Home]]]:
        """(estimated transfers, homes of the row's slots, homes of each remainder's loops)
        with the row's cycle laid out before the remainders, or after them."""
        blocked = self._blocked(involved)
        lim = self.profile.rack_limit
        cost = 0

        def lay(desired: list[list[Home]], sources: list[list[Needle]]) -> list[Home]:
            nonlocal blocked, cost
            args = dict(anchor=self._anchor(involved, len(desired)),
                        needles=self.profile.needles, blocked=blocked, where=where)
            homes = layout_cycle(desired, **args, weigh_splits=self.weigh_splits).homes
            if not self.weigh_splits and not self.weighing_differs:
                self.weighing_differs = layout_cycle(desired, **args,
                                                     weigh_splits=True).homes != homes
            blocked = blocked | set(homes)
            cost += sum(estimate_transfers(n, needle_of(*h), lim)
                        for src, h in zip(sources, homes, strict=True) for n in src)
            return homes

        def lay_row() -> list[Home]:
            sources = [[self.tokens[t].needle for t in ([x] if kind == "t" else ptoks[x])]
                       for kind, x in post]
            return lay([self._desired(kind, x, ptoks) for kind, x in post], sources)

        def lay_rest() -> list[list[Home]]:
            return [lay([[home_of(self.tokens[t].needle)] for t in rest],
                        [[self.tokens[t].needle] for t in rest]) for rest in remainders]

        if rest_first:
            rest_homes = lay_rest()
            post_homes = lay_row()
        else:
            post_homes = lay_row()
            rest_homes = lay_rest()
        return cost, post_homes, rest_homes

    # -- knitting ----------------------------------------------------------------------------
    def _direction(self, needle: Needle, forward: bool) -> str:
        return "+" if (needle.bed == "f") == forward else "-"

    def _slot_of_yarn(self, post: list[tuple[str, int]], targets: list[Needle]) -> int:
        """Slot the yarn's last stitch leads to (-1 if the yarn has not knit yet)."""
        y = self.yarn
        if y.last == NONE:
            return -1
        for i, (kind, x) in enumerate(post):
            if kind == "n" and y.last in self.parents[x]:
                return i
            if kind == "t" and self.tokens[x].owner == y.last:
                return i
        if y.needle is None:
            return -1
        return min(range(len(post)), key=lambda i: (targets[i].bed != y.needle.bed,
                                                    abs(targets[i].index - y.needle.index)))

    def _knit(self, r: int, post: list[tuple[str, int]], arc: list[int],
              targets: list[Needle], closed: bool, has_parents: bool) -> None:
        c = self.yarn.carrier
        assert c is not None
        m = len(post)
        info = self.infos[r]
        kind_text = "closed" if closed else "short row"
        ops1: dict[int, int] = {}
        ops2: dict[int, int] = {}
        course1, course2, fwd1, fwd2 = self._courses(post, arc, targets, closed)
        first = targets[course1[0]]
        y = self.yarn.needle
        span = max(abs(first.index - y.index) if y is not None else 0,
                   self.b.float_from_held(c, first))
        if not self.b.fresh(c) and span > min(MAX_FLOAT, self.profile.max_float):
            # the row starts far from where the yarn is: a fresh yarn rather than a long float
            self.b.comment(f"row {r} starts {span} needles from the yarn: new yarn")
            self._end_yarn()
            self._start_yarn(self.main)
            c = self.main
            course1, course2, fwd1, fwd2 = self._courses(post, arc, targets, closed)
        if self.b.fresh(c):
            c = self._pick_carrier([targets[i] for i in course1[:2]], f"knit-graph row {r}")
        self.b.comment(f"row {r} ({kind_text}, {len(info.nodes)} nodes): course 1 of 2")
        if has_parents:
            for i in course1:
                v = post[i][1]
                n = targets[i]
                stitch = self.b.knit if self.parents[v] else self.b.tuck  # cast on in place
                ops1[v] = stitch(self._direction(n, fwd1), n, c, node_tag(v, 1))
                self.loops[n] = 1
        elif closed:
            # tuck cast-on on alternate needles, then the others: the yarn zigzags and holds
            # (the second round ends on the last slot, so course 2 follows on round the tube)
            for parity in (1, 0):
                for j, i in enumerate(course1):
                    if (m - 1 - j) % 2 == parity:
                        v = post[i][1]
                        n = targets[i]
                        ops1[v] = self.b.tuck(self._direction(n, fwd1), n, c, node_tag(v, 1))
                        self.loops[n] = 1
        else:
            # an open cast-on (a sheet, or a lone node the planner started a wale at): tucks
            # on alternate slots there, the others back, then course 2 there again
            back = course1[1::2][::-1]
            for seq, fwd in ((course1[::2], fwd1), (back, not fwd1)):
                for i in seq:
                    v = post[i][1]
                    n = targets[i]
                    ops1[v] = self.b.tuck(self._direction(n, fwd), n, c, node_tag(v, 1))
                    self.loops[n] = 1
            if back:
                course2, fwd2 = course1, fwd1
        for v in ops1:
            for t in self.by_child.pop(v, []):
                self.tokens.pop(t)
        if not closed:
            self._turn(post, course1[-1], fwd1)
        self.b.release()
        self.b.comment(f"row {r} ({kind_text}): course 2 of 2")
        for i in course2:
            v = post[i][1]
            n = targets[i]
            d = self._direction(n, fwd2)
            if len(self.children[v]) == 2:
                park = park_of(n)
                if self.loops.get(park):
                    raise ScheduleError(f"knit-graph row {r}: node {v} increases but {park} "
                                        "(where its first loop goes) is not free")
                ops2[v] = self.b.split(d, n, park, c, node_tag(v, 2))
                self.loops[park] = self.loops.pop(n, 0)
                self.loops[n] = 1
            else:
                ops2[v] = self.b.knit(d, n, c, node_tag(v, 2))
        if not closed:
            self._turn(post, course2[-1], fwd2)
        for v in ops1:
            self.node_ops[v] = (ops1[v], ops2[v])
        self.yarn.last = post[course2[-1]][1]
        self.yarn.forward = fwd2
        self.yarn.needle = targets[course2[-1]]

    def _courses(self, post: list[tuple[str, int]], arc: list[int], targets: list[Needle],
                 closed: bool) -> tuple[list[int], list[int], bool, bool]:
        """Slot order and travel direction of the row's two courses. The yarn goes on from
        where it is; a fresh yarn (its ``inhook`` still to come) starts at the end that lets
        its first pass run away from the yarn inserting hook (``MachineProfile.hook_side``)."""
        m = len(post)
        fresh = self.yarn.carrier is not None and self.b.fresh(self.yarn.carrier)
        yslot = -1 if fresh else self._slot_of_yarn(post, targets)
        away = self.b.away_from_hook
        sign = self.profile.hook_sign
        if closed:
            if fresh:  # the hook-most slot whose stitch runs away from the hook
                ok = [i for i in range(m) if self._direction(targets[i], True) == away]
                start = max(ok or range(m), key=lambda i: targets[i].index * sign)
            elif yslot < 0:
                start = min(range(m), key=lambda i: (targets[i].bed != "f", targets[i].index))
            else:
                start = (yslot + 1) % m if self.yarn.forward else yslot
            course1 = [(start + i) % m for i in range(m)]
            return course1, course1, True, True
        if fresh:
            def score(fwd: bool) -> tuple[bool, int]:
                n = targets[arc[0] if fwd else arc[-1]]
                return self._direction(n, fwd) == away, n.index * sign
            fwd1 = max((True, False), key=score)
        elif yslot < 0:
            fwd1 = True
        else:
            d0 = min((yslot - arc[0]) % m, (arc[0] - yslot) % m)
            d1 = min((yslot - arc[-1]) % m, (arc[-1] - yslot) % m)
            fwd1 = d0 <= d1
        course1 = arc if fwd1 else arc[::-1]
        return course1, course1[::-1], fwd1, not fwd1

    def _turn(self, post: list[tuple[str, int]], end: int, forward: bool) -> None:
        """Tuck on the loop beyond a short row's end (a miss where a tuck could overfill)."""
        m = len(post)
        beyond = (end + (1 if forward else -1)) % m
        kind, x = post[beyond]
        if kind != "t":
            return
        tok = self.tokens[x]
        n = tok.needle
        d = self._direction(n, forward)
        ok = (tok.child != NONE and len(self.parents[tok.child]) == 1
              and self.loops.get(n, 0) == 1 and self.profile.max_stacked >= 2
              and not n.index % 2 == (0 if n.bed == "b" else 1))  # not a parked loop
        if ok:
            self.b.tuck(d, n, self.yarn.carrier or "", "turn")
            self.loops[n] += 1
            tok.tucks += 1
        else:
            self.b.miss(d, n, self.yarn.carrier or "")

    def _emit_tokens(self, v: int, n: Needle) -> list[int]:
        kids = self.children[v]
        if not kids:
            tid = self._new_id()
            self.tokens[tid] = Token(v, NONE, n)
            return [tid]
        out = []
        for j, child in enumerate(kids):
            tid = self._new_id()
            self.tokens[tid] = Token(v, child, n if j == 0 else park_of(n))
            self.by_child.setdefault(child, []).append(tid)
            out.append(tid)
        return out

    # -- finishing ---------------------------------------------------------------------------
    def _maybe_finish(self, cids: list[int]) -> None:
        for cid in cids:
            if cid in self.cycles and all(self.tokens[t].child == NONE
                                          for t in self.cycles[cid]):
                self._finish_cycle(cid)

    def _finish_cycle(self, cid: int) -> None:
        toks = self.cycles[cid]
        mine = self.yarn.carrier is not None and any(
            self.tokens[t].owner == self.yarn.last for t in toks)
        if not mine:
            self._end_yarn()
        m = len(toks)
        start = 0
        if mine and self.finish == "bind-off":
            iz = next(i for i, t in enumerate(toks) if self.tokens[t].owner == self.yarn.last)
            start = (iz + 1) % m if self.yarn.forward else iz
        else:
            # a fresh yarn: start on the hook-most loop knit away from the yarn inserting hook
            away, sign = self.b.away_from_hook, self.profile.hook_sign
            ok = [i for i in range(m)
                  if self._direction(self.tokens[toks[i]].needle, True) == away]
            start = max(ok or range(m), key=lambda i: self.tokens[toks[i]].needle.index * sign)
        order = [toks[(start + i) % m] for i in range(m)]
        needles = [self.tokens[t].needle for t in order]
        if self.finish == "bind-off":
            carrier = self.yarn.carrier
            if not mine:
                self._start_yarn(self.main)
                carrier = self._pick_carrier(needles[:2] + needles[-1:], "bind-off")
            assert carrier is not None
            bind_off(self.b, self.mover, self.loops, needles, carrier,
                     away=self.b.away_from_hook if not mine else None)
        else:
            self._end_yarn()
            assert self.waste is not None
            self._start_yarn(self.waste)
            waste_and_drop(self.b, self.loops, needles, self.waste)
        for t in toks:
            self.tokens.pop(t)
        self._drop_cycle(cid)
        self.yarn = _Yarn()


def _cuts(cyc: list[int], consumed: set[int]) -> list[list[int]]:
    """``cyc`` rotated to start at each end of each stretch of loops in ``consumed`` (where a
    short row enters or leaves the tube), so walks of two tubes can be joined there."""
    m = len(cyc)
    inside = [t in consumed for t in cyc]
    cuts = [i for i in range(m) if inside[i] != inside[i - 1]] or [0]
    return [cyc[i:] + cyc[:i] for i in cuts]


def _product(options: list[list[list[int]]]) -> list[tuple[list[int], ...]]:
    """Every choice of one walk per tube (cycles after the first in both orders are the
    same cyclic sequence for two tubes; for three, both orders of the later ones)."""
    out: list[tuple[list[int], ...]] = [()]
    for opts in options:
        out = [prev + (o,) for prev in out for o in opts]
    if len(options) == 3:
        out += [(a, c, b) for a, b, c in out]
    return out
