"""The virtual V-bed: executes knitout instructions under a machine profile's rules.

This is the project's one model of the machine's needle beds. The simulator runs decoded
programs on it, and the scheduler checks its own output on it. It records the fabric it makes
(``planner.knitout.fabric.Fabric``) and raises ``BedError`` (a ``KnitoutError``, so the message
names the knitout line) at the first instruction the machine could not do.

API::

    bed = VirtualBed(profile, source="program.k")
    bed.execute(ins)            # one instruction (``line=`` overrides ins.line in errors)
    fabric = bed.run(program)   # every instruction, then finish(); progress per ~10 % of work
    fabric = bed.finish()       # end-of-program checks: nothing live, carriers out, hook empty
    bed.racking, bed.carriers_in, bed.hooked, bed.loops_on(needle), bed.live_needles(),
    bed.passes (carriage passes started so far), bed.fabric

Rules (conventions of ``planner.knitout.program``: back needle ``b n`` faces ``f (n + R)``):

* Needles: hooks ``f``/``b`` and sliders ``fs``/``bs`` numbered 1..profile.needles; sliders only
  if ``profile.sliders``. Loops are formed (knit, tuck, split) on hooks only.
* Carriers: names from ``profile.carriers``; a carrier must be brought in (``in``/``inhook``)
  before it knits, tucks, splits or misses, and at most ``MAX_PLATED`` carriers feed one
  operation. One carrier set at a time on the yarn inserting hook; ``releasehook`` names
  exactly that set after it formed at least one loop; ``outhook`` needs a free hook, ``out`` a
  carrier not on the hook; a carrier taken out must have formed a loop.
* Yarn inserting hook (``profile.hook_side``, ``hook_reach``; the SWG's is at the right): the
  hook holds a new yarn's end just beyond the yarn's first stitch, so the first loop the hooked
  set forms must be made moving away from the hook (``-`` for a right hook); until
  ``releasehook`` no carrier may stitch or miss on the hook's side of that first stitch (the
  hook and the yarn end are there), and no needle within ``hook_reach`` needles beyond it may
  transfer or drop. Positions are slots: a front needle's index, a back needle's index plus
  the racking.
* Floats: a loop formed more than ``profile.max_float`` slots from the carrier's previous loop
  (while that loop is still on a needle) is a long float the machine would snag. A carrier's
  yarn is one strand across ``outhook`` and a later ``inhook``, as in the peer model
  (``planner.knitout.peer``): a carrier brought back in must start near its last loop that is
  still held, or another carrier is used.
* Racking: |R| <= profile.rack_limit; the fraction of R is 0 or 0.25 (quarter pitch, for
  two-bed passes). Transfers (``xfer`` / split) need an integer racking, needles on opposite
  sides (hook to hook or hook to slider of the other bed, never slider to slider) and aligned:
  ``f n`` <-> ``b (n - R)``.
* At most ``profile.max_stacked`` loops on one needle after a tuck, transfer or split.
* Dropping: a loop that was pulled through other loops (it has parents) may be dropped only
  once every carrier that made it is out. While its yarn is still in, that loop is fabric
  being knit and dropping it would ladder the wale ("a loop dropped while it should hold").
  A finish therefore takes its carrier out first: the bind-off's tail loop or the waste-yarn
  section are dropped after ``outhook``. Loops with no parents (tucks, anchors, loops knit on
  an empty needle) unravel nothing and may be dropped at any time. Whether the *last course of
  the fabric* is secured (bound off or held by waste yarn) is a property of the fabric, checked
  against the knit graph by the scheduler's fidelity proof, not by the bed.
* End (``finish``): no loop live on any needle, every carrier out, the hook empty.

Passes: a carriage pass is a maximal run of needle operations of one kind (yarn: knit, tuck,
split with carriers, miss; transfer; drop) with the same direction, carriers, racking and stitch
and speed numbers, whose needles advance in the pass direction (a back needle's position is its
index + racking). ``count_passes`` splits a program the same way without executing it, so a
simulator can say "pass n of N".
"""

from __future__ import annotations

from collections.abc import Iterable

from planner.errors import KnitoutError
from planner.knitout.fabric import Drop, Fabric, Loop
from planner.knitout.program import Instruction, Needle, Program
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress

#: SWG carriages plate at most two yarns in one operation.
MAX_PLATED = 2


#: ``BedError.rule`` values: which machine rule an instruction broke.
RULES = ("carrier", "hook", "float", "needle", "slider", "rack", "transfer", "stack", "drop",
         "range", "direction", "end")


class BedError(KnitoutError):
    """An instruction the machine cannot do (names the knitout line); ``rule`` is one of
    ``RULES``, so callers (the simulator's fault codes) need not read the message."""

    def __init__(self, message: str, *, rule: str = "range", line: int | None = None,
                 path: str | None = None):
        super().__init__(message, line=line, path=path)
        self.rule = rule


def _pass_kind(ins: Instruction) -> str | None:
    if ins.op in ("xfer",) or (ins.op == "split" and not ins.carriers):
        return "xfer"
    if ins.op in ("drop", "amiss") or (ins.op in ("knit", "tuck") and not ins.carriers):
        return "drop"
    if ins.op in ("knit", "tuck", "split", "miss"):
        return "yarn"
    return None


class PassCounter:
    """Splits a stream of instructions into carriage passes (see the module docstring)."""

    def __init__(self) -> None:
        self.passes = 0
        self.racking: float = 0.0
        self._stitch: object = None
        self._speed: object = None
        self._key: tuple | None = None
        self._last: tuple[float, Needle] | None = None

    def feed(self, ins: Instruction) -> bool:
        """Account for ``ins``; True if it starts a new pass."""
        if ins.op == "rack" and isinstance(ins.value, (int, float)):
            self.racking = float(ins.value)
            return False
        if ins.op == "x-stitch-number":
            self._stitch = ins.value
            return False
        if ins.op == "x-speed-number":
            self._speed = ins.value
            return False
        kind = _pass_kind(ins)
        if kind is None or ins.needle is None:
            return False
        direction = ins.direction if kind == "yarn" else None
        key = (kind, direction, tuple(ins.carriers) if kind == "yarn" else (), self.racking,
               self._stitch, self._speed)
        pos = ins.needle.index + (self.racking if not ins.needle.is_front else 0.0)
        new = key != self._key or self._last is None
        if not new and direction is not None:
            last_pos, last_needle = self._last  # type: ignore[misc]
            step = (pos - last_pos) * (1 if direction == "+" else -1)
            new = step < 0 or (step == 0 and last_needle == ins.needle)
        self._key = key
        self._last = (pos, ins.needle)
        if new:
            self.passes += 1
        return new


def count_passes(instructions: Iterable[Instruction]) -> int:
    """Number of carriage passes in a program (the split ``VirtualBed`` counts with)."""
    counter = PassCounter()
    for ins in instructions:
        counter.feed(ins)
    return counter.passes


def instruction_lines(program: Program) -> list[int]:
    """The line each instruction has in ``knitout_text(program)`` (the writer's layout)."""
    line = 1 + len(program.headers)
    out = []
    for i in range(len(program.instructions)):
        line += len(program.comments.get(i, ())) + 1
        out.append(line)
    return out


class VirtualBed:
    """Needle beds, carriers and hook of one machine; see the module docstring for the rules."""

    def __init__(self, profile: MachineProfile, *, source: str | None = None):
        self.profile = profile
        self.source = source
        self.racking: float = 0.0
        self.fabric = Fabric()
        self._loops: dict[Needle, list[int]] = {}
        self._in: dict[str, bool] = {}  # carrier -> has formed a loop since it came in
        self._hook: tuple[str, ...] = ()
        self._hook_used = False
        self._hook_first: tuple[float, Needle] | None = None  # slot and needle of its first loop
        self._where: dict[int, Needle] = {}  # loop id -> needle holding it (live loops only)
        self._last_loop: dict[str, int] = {}  # carrier -> its yarn's latest loop
        self._passes = PassCounter()
        self._op_index = 0
        self._line = 0

    # -- state -------------------------------------------------------------------------------
    @property
    def carriers_in(self) -> tuple[str, ...]:
        return tuple(self._in)

    @property
    def hooked(self) -> tuple[str, ...]:
        return self._hook

    @property
    def passes(self) -> int:
        return self._passes.passes

    def loops_on(self, needle: Needle) -> tuple[int, ...]:
        return tuple(self._loops.get(needle, ()))

    def live_needles(self) -> list[Needle]:
        return sorted(n for n, loops in self._loops.items() if loops)

    def lose_loops(self, needle: Needle) -> tuple[int, ...]:
        """A machine fault, not an instruction: the loops on ``needle`` fall off (recorded as
        a drop, so the fabric shows the ladder a later course knits there)."""
        loops = tuple(self._loops.pop(needle, ()))
        if loops:
            self.fabric.drops.append(Drop(needle, loops, self._op_index, self._line))
        return loops

    # -- execution ---------------------------------------------------------------------------
    def _fail(self, ins: Instruction, message: str, rule: str) -> BedError:
        return BedError(f"{ins.op}: {message}", rule=rule, line=self._line or None,
                        path=self.source)

    def execute(self, ins: Instruction, line: int | None = None) -> None:
        """Carry out one instruction; raises ``BedError`` if the machine cannot."""
        self._line = line if line is not None else ins.line
        self._passes.feed(ins)
        op = ins.op
        handler = getattr(self, "_op_" + op.replace("-", "_"), None)
        if handler is not None:
            handler(ins)
        elif ins.is_needle_op:
            raise AssertionError(f"no handler for needle op {op}")  # OPCODES and bed agree
        self.fabric.passes = self.passes
        self._op_index += 1

    def run(self, program: Program, progress: Progress = no_progress) -> Fabric:
        """Execute a whole program and check its end; instructions made in code (line 0) are
        named by the line they get in ``knitout_text(program)``."""
        lines = instruction_lines(program)
        total = len(program.instructions)
        step = max(1, total // 10)
        for i, ins in enumerate(program.instructions):
            self.execute(ins, line=ins.line or lines[i])
            if i % step == 0:
                progress("bed", i / max(1, total), f"pass {self.passes}")
        progress("bed", 1.0, f"{self.passes} passes, {len(self.fabric.loops)} loops")
        return self.finish()

    def finish(self) -> Fabric:
        """Check the end of a program: nothing live, carriers out, hook empty."""
        if self._hook:
            raise BedError(f"end of program: carriers {' '.join(self._hook)} still on the yarn "
                           "inserting hook; add 'releasehook' after their first stitches",
                           rule="end", path=self.source)
        if self._in:
            raise BedError(f"end of program: carriers {' '.join(self._in)} are still in; take "
                           "them out with 'outhook' (or 'out')", rule="end", path=self.source)
        live = self.live_needles()
        if live:
            shown = " ".join(str(n) for n in live[:8]) + (" …" if len(live) > 8 else "")
            raise BedError(f"end of program: {len(live)} needles still hold loops ({shown}); "
                           "bind off or drop them after a waste-yarn section", rule="end",
                           path=self.source)
        return self.fabric

    # -- checks ------------------------------------------------------------------------------
    def _check_needle(self, ins: Instruction, needle: Needle | None) -> Needle:
        if needle is None:
            raise self._fail(ins, "needs a needle", "needle")
        if not (1 <= needle.index <= self.profile.needles):
            raise self._fail(ins, f"needle {needle} is outside the bed (1..{self.profile.needles}"
                             f" on the {self.profile.model})", "needle")
        if needle.is_slider and not self.profile.sliders:
            raise self._fail(ins, f"needle {needle} is a slider and the {self.profile.model} "
                             "profile has no sliders", "slider")
        return needle

    def _check_carriers(self, ins: Instruction, *, must_be_in: bool) -> tuple[str, ...]:
        cs = tuple(ins.carriers)
        for c in cs:
            if c not in self.profile.carriers:
                raise self._fail(ins, f"unknown carrier {c!r} (the {self.profile.model} has "
                                 f"{' '.join(self.profile.carriers)})", "carrier")
        if len(set(cs)) != len(cs):
            raise self._fail(ins, f"carrier set {' '.join(cs)} names a carrier twice", "carrier")
        if must_be_in:
            for c in cs:
                if c not in self._in:
                    raise self._fail(ins, f"carrier {c} is not in; bring it in with "
                                     f"'inhook {c}' first", "carrier")
            if len(cs) > MAX_PLATED:
                raise self._fail(ins, f"{len(cs)} carriers in one operation; the machine plates "
                                 f"at most {MAX_PLATED}", "carrier")
        return cs

    def _check_direction(self, ins: Instruction) -> None:
        if ins.direction not in ("+", "-"):
            raise self._fail(ins, f"direction must be '+' or '-', got {ins.direction!r}",
                             "direction")

    def _check_stack(self, ins: Instruction, needle: Needle) -> None:
        n = len(self._loops.get(needle, ()))
        if n > self.profile.max_stacked:
            raise self._fail(ins, f"{n} loops on {needle}; the machine holds at most "
                             f"{self.profile.max_stacked} per needle", "stack")

    def _slot(self, needle: Needle) -> float:
        return needle.index + (0.0 if needle.is_front else self.racking)

    def _beyond_first(self, needle: Needle) -> float:
        """How far ``needle`` lies on the hook's side of the hooked yarn's first stitch (slots;
        <= 0: on the working side); 0 when the hook holds nothing or has not been placed."""
        if not self._hook or self._hook_first is None:
            return 0.0
        return (self._slot(needle) - self._hook_first[0]) * self.profile.hook_sign

    def _check_hook_stitch(self, ins: Instruction, needle: Needle, forms: bool) -> None:
        """The yarn inserting hook rules for a stitch or miss (module docstring)."""
        if not self._hook:
            return
        side = self.profile.hook_side
        if self._hook_first is None:
            if forms and set(ins.carriers) & set(self._hook):
                away = "-" if side == "right" else "+"
                if ins.direction != away:
                    raise self._fail(ins, f"carriers {' '.join(self._hook)} are on the yarn "
                                     f"inserting hook at the {side}, so their first pass must "
                                     f"run away from it ('{away}'), not '{ins.direction}'; "
                                     f"start the course at its {side} end", "hook")
            return
        if self._beyond_first(needle) > 0:
            first = self._hook_first[1]
            raise self._fail(ins, f"{needle} is {side} of {first}, the first stitch of carriers "
                             f"{' '.join(self._hook)} on the yarn inserting hook; "
                             f"'releasehook {' '.join(self._hook)}' before working there",
                             "hook")

    def _check_hook_reach(self, ins: Instruction, needle: Needle) -> None:
        if 0 < self._beyond_first(needle) <= self.profile.hook_reach:
            raise self._fail(ins, f"{needle} is within the yarn inserting hook's reach "
                             f"({self.profile.hook_reach} needles {self.profile.hook_side} of "
                             f"{self._hook_first[1]}); 'releasehook' first", "hook")

    def _check_float(self, ins: Instruction, needle: Needle, carriers: tuple[str, ...]) -> None:
        for c in carriers:
            last = self._where.get(self._last_loop.get(c, -1))
            if last is None:
                continue
            span = abs(self._slot(needle) - self._slot(last))
            if span > self.profile.max_float:
                raise self._fail(ins, f"carrier {c} would float {span:g} needles from its last "
                                 f"loop on {last} to {needle}; the profile's max_float is "
                                 f"{self.profile.max_float}: knit the row from its near end, "
                                 "or bring a fresh carrier in near it", "float")

    def _form(self, ins: Instruction, needle: Needle, kind: str, parents: tuple[int, ...],
              carriers: tuple[str, ...]) -> int:
        self._check_hook_stitch(ins, needle, forms=True)
        self._check_float(ins, needle, carriers)
        loop = Loop(len(self.fabric.loops), needle, carriers, kind, parents, self._op_index,
                    self._line, self._passes.passes - 1)
        self.fabric.loops.append(loop)
        for c in carriers:
            self._in[c] = True
            self._last_loop[c] = loop.id
        if self._hook and set(carriers) & set(self._hook):
            self._hook_used = True
            if self._hook_first is None:
                self._hook_first = (self._slot(needle), needle)
        if kind == "knit":
            for p in parents:
                self._where.pop(p, None)  # pulled through: off the needle, into the fabric
        self._where[loop.id] = needle
        return loop.id

    def _drop(self, ins: Instruction, needle: Needle) -> None:
        self._check_hook_reach(ins, needle)
        loops = self._loops.pop(needle, [])
        for lid in loops:
            self._where.pop(lid, None)
        for lid in loops:
            loop = self.fabric.loops[lid]
            still_in = [c for c in loop.carriers if c in self._in]
            if loop.parents and still_in:
                raise self._fail(ins, f"{needle} holds a loop (made at line {loop.line} by "
                                 f"carrier {' '.join(loop.carriers)}) that is still being knit; "
                                 "dropping it would ladder the fabric. Take carrier "
                                 f"{' '.join(still_in)} out first, or transfer the loop", "drop")
        if loops:
            self.fabric.drops.append(Drop(needle, tuple(loops), self._op_index, self._line))

    def _transfer(self, ins: Instruction, src: Needle, dst: Needle | None) -> None:
        dst = self._check_needle(ins, dst)
        if src.is_slider and dst.is_slider:
            raise self._fail(ins, f"{src} -> {dst} moves slider to slider; go through a hook",
                             "transfer")
        if src.is_front == dst.is_front:
            raise self._fail(ins, f"{src} -> {dst} stays on one bed; a transfer goes to the "
                             "opposite bed", "transfer")
        r = self.racking
        if r != int(r):
            raise self._fail(ins, f"transfer at fractional racking {r:g}; rack to an integer "
                             "first", "transfer")
        front, back = (src, dst) if src.is_front else (dst, src)
        if front.index != back.index + int(r):
            raise self._fail(ins, f"{src} and {dst} are not aligned at racking {int(r)} "
                             f"(b{back.index} faces f{back.index + int(r)}); rack "
                             f"{front.index - back.index} to transfer between them", "transfer")
        self._check_hook_reach(ins, src)
        self._check_hook_reach(ins, dst)
        moved = self._loops.pop(src, [])
        if moved:
            self._loops.setdefault(dst, []).extend(moved)
            for lid in moved:
                self._where[lid] = dst
        self.fabric.transfers += 1
        self._check_stack(ins, dst)

    # -- operations --------------------------------------------------------------------------
    def _op_in(self, ins: Instruction) -> None:
        cs = self._check_carriers(ins, must_be_in=False)
        if not cs:
            raise self._fail(ins, "needs at least one carrier", "carrier")
        for c in cs:
            if c in self._in:
                raise self._fail(ins, f"carrier {c} is already in", "carrier")
            self._in[c] = False

    def _op_inhook(self, ins: Instruction) -> None:
        if self._hook:
            raise self._fail(ins, f"the yarn inserting hook still holds carriers "
                             f"{' '.join(self._hook)}; 'releasehook {' '.join(self._hook)}' "
                             "first", "hook")
        self._op_in(ins)
        self._hook = tuple(ins.carriers)
        self._hook_used = False
        self._hook_first = None

    def _op_releasehook(self, ins: Instruction) -> None:
        cs = self._check_carriers(ins, must_be_in=False)
        if not self._hook:
            raise self._fail(ins, f"releasehook {' '.join(cs)} without an 'inhook' holding them",
                             "hook")
        if set(cs) != set(self._hook):
            raise self._fail(ins, f"the hook holds {' '.join(self._hook)}, not {' '.join(cs)}",
                             "hook")
        if not self._hook_used:
            raise self._fail(ins, f"releasehook before carriers {' '.join(cs)} made a stitch; "
                             "knit at least one loop first", "hook")
        self._hook = ()
        self._hook_first = None

    def _take_out(self, ins: Instruction) -> None:
        cs = self._check_carriers(ins, must_be_in=False)
        for c in cs:
            if c not in self._in:
                raise self._fail(ins, f"carrier {c} is not in", "carrier")
            if not self._in[c]:
                raise self._fail(ins, f"carrier {c} never made a loop since it came in", "carrier")
        for c in cs:
            del self._in[c]

    def _op_out(self, ins: Instruction) -> None:
        if set(ins.carriers) & set(self._hook):
            raise self._fail(ins, f"carriers {' '.join(self._hook)} are on the hook; "
                             "'releasehook' them before 'out'", "hook")
        self._take_out(ins)

    def _op_outhook(self, ins: Instruction) -> None:
        if self._hook:
            raise self._fail(ins, f"the yarn inserting hook still holds carriers "
                             f"{' '.join(self._hook)}; 'releasehook' them first", "hook")
        self._take_out(ins)

    def _op_rack(self, ins: Instruction) -> None:
        r = ins.value
        if not isinstance(r, (int, float)):
            raise self._fail(ins, f"racking must be a number, got {r!r}", "rack")
        if abs(r) > self.profile.rack_limit:
            raise self._fail(ins, f"racking {r:g} is beyond the {self.profile.model} limit of "
                             f"±{self.profile.rack_limit}", "rack")
        frac = r - int(r // 1)
        if frac not in (0.0, 0.25):
            raise self._fail(ins, f"racking {r:g}: only whole pitches or whole + 0.25 (quarter "
                             "pitch) are possible", "rack")
        self.racking = float(r)
        self.fabric.max_abs_rack = max(self.fabric.max_abs_rack, abs(self.racking))

    def _op_knit(self, ins: Instruction) -> None:
        needle = self._check_needle(ins, ins.needle)
        if not ins.carriers:
            self._drop(ins, needle)
            return
        self._check_direction(ins)
        cs = self._check_carriers(ins, must_be_in=True)
        if needle.is_slider:
            raise self._fail(ins, f"cannot knit on slider {needle}; loops form on hooks only",
                             "slider")
        parents = tuple(self._loops.get(needle, ()))
        self._loops[needle] = [self._form(ins, needle, "knit", parents, cs)]

    def _op_tuck(self, ins: Instruction) -> None:
        needle = self._check_needle(ins, ins.needle)
        if not ins.carriers:
            return  # a-miss: the needle moves, no yarn
        self._check_direction(ins)
        cs = self._check_carriers(ins, must_be_in=True)
        if needle.is_slider:
            raise self._fail(ins, f"cannot tuck on slider {needle}; loops form on hooks only",
                             "slider")
        self._loops.setdefault(needle, []).append(self._form(ins, needle, "tuck", (), cs))
        self._check_stack(ins, needle)

    def _op_split(self, ins: Instruction) -> None:
        needle = self._check_needle(ins, ins.needle)
        if not ins.carriers:
            self._transfer(ins, needle, ins.needle2)
            return
        self._check_direction(ins)
        cs = self._check_carriers(ins, must_be_in=True)
        if needle.is_slider:
            raise self._fail(ins, f"cannot split from slider {needle}", "slider")
        parents = tuple(self._loops.get(needle, ()))
        self._transfer(ins, needle, ins.needle2)
        self.fabric.transfers -= 1  # a split with yarn is a stitch, not a transfer
        self._loops[needle] = [self._form(ins, needle, "split", parents, cs)]

    def _op_miss(self, ins: Instruction) -> None:
        needle = self._check_needle(ins, ins.needle)
        self._check_direction(ins)
        self._check_carriers(ins, must_be_in=True)
        self._check_hook_stitch(ins, needle, forms=False)

    def _op_drop(self, ins: Instruction) -> None:
        self._drop(ins, self._check_needle(ins, ins.needle))

    def _op_amiss(self, ins: Instruction) -> None:
        self._check_needle(ins, ins.needle)

    def _op_xfer(self, ins: Instruction) -> None:
        self._transfer(ins, self._check_needle(ins, ins.needle), ins.needle2)

    def _op_x_stitch_number(self, ins: Instruction) -> None:
        self._check_range(ins, "stitch_range")

    def _op_x_speed_number(self, ins: Instruction) -> None:
        self._check_range(ins, "speed_range")

    def _check_range(self, ins: Instruction, key: str) -> None:
        lo, hi = getattr(self.profile, key)
        v = ins.value
        if not isinstance(v, int) or not (lo <= v <= hi):
            raise self._fail(ins, f"value {v!r} is outside the profile's {key} {lo}..{hi}", "range")
