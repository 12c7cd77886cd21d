"""Pass formation: a knitout ``Program`` → the carriage passes (``Pass``) of its ``.dat`` rows.

Rules (dat-format.md §1.4-1.6, §2.5-2.9), applied in program order:

* A needle operation joins the last pass when that pass is of the same kind with the same
  direction, racking, carriers, stitch, speed and presser mode, no pause or carrier insertion
  stands between them, and its slot lies beyond the pass's last slot in the carriage direction
  (directed rows) or is still free (drop, a-miss and transfer rows, which have no direction of
  their own). At quarter-pitch racking a front and a back knit/tuck may share a slot (front
  first going right, back first going left) and become one pair colour; nothing else shares.
* Transfers and carrier-less splits form their own ``xfer`` rows; hook↔hook, hook→slider and
  slider→hook transfers are separate rows (L13).
* ``in``/``inhook`` mark carriers; their first pass carries the gripper code (R10) and, for
  ``inhook``, hook-in (R15 = 10). ``out``/``outhook`` merge into the last pass when it is a
  rightward pass of exactly those carriers without a gripper code, otherwise they add a
  rightward soft-miss row at the carriers' last slot. ``releasehook`` adds a soft-miss row in
  the direction of the hooked carriers' first pass (after an empty opposite move if the carriage
  is on the wrong side: a hook release may not be a carriage-move row).
* Carriers have physical positions (just left or right of a slot; scale 4 per slot so that the
  back needle of a quarter-pitch slot sits between). Before a yarn pass whose carrier is on the
  wrong side of its first needle a one-slot kickback row moves it there.
* The carriage starts on the right (after the fixed rows) and every row moves it across; a
  directed row that must start from the side it would end on gets R5 = 2 (carriage move).

Everything the SWG cannot express is refused with a ``DatEncodeError`` naming the knitout line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drivers.shima import codes
from drivers.shima.errors import DatEncodeError
from drivers.shima.passes import AMISS, DROP, MOVE, SPLIT, XFER, YARN, Pass
from planner.knitout.program import Instruction, Program
from planner.profile import MachineProfile

MAX_RACK = 8  # the format's L2 range (converter limit)
MAX_HEIGHT = 0xFFFF  # rows of a .dat (u16 bounds)
FIXED_ROWS = 19  # blank, fixed and width-line rows around the passes (dat-format.md §2.3)
POSITIONS = ("Left", "Center", "Right", "Keep")
#: Kniterate-only extensions: meaningless on the SWG, ignored with a warning (dat-format §1.6).
IGNORED_EXTENSIONS = frozenset({
    "x-carrier-spacing", "x-carrier-stopping-distance", "x-roller-advance",
    "x-add-roller-advance", "x-xfer-style", "x-end-pass", "x-vis-color",
})
LEFT, RIGHT = "left", "right"


@dataclass
class Formation:
    """The passes of a program and where its design sits on the bed.

    ``min_slot``..``max_slot`` are the slots used; ``position`` the position code (§2.4);
    ``end_side`` the carriage side after the last pass; ``pause_at_end`` a ``pause`` after the
    last pass (it goes on the first finishing row).
    """

    passes: list[Pass]
    min_slot: int
    max_slot: int
    position: int
    end_side: str
    pause_at_end: bool

    @property
    def needles(self) -> int:
        return self.max_slot - self.min_slot + 1


def form_passes(program: Program, profile: MachineProfile | None = None, *,
                source: str | None = None, warnings: list[str] | None = None) -> Formation:
    """Group ``program`` into passes for ``profile`` (default SWG091N2).

    ``source`` names the file in errors; ``warnings`` (if given) receives one message per
    ignored extension.
    """
    return _Former(program, profile or MachineProfile(), source, warnings).run()


def _header_line(program: Program, name: str) -> int | None:
    """Line of header ``name`` in a parsed file (headers follow the magic line)."""
    lines = getattr(program, "header_lines", {})
    if name in lines:
        return lines[name]
    names = list(program.headers)
    return names.index(name) + 2 if name in names else None


class _Former:
    def __init__(self, program: Program, profile: MachineProfile, source: str | None,
                 warnings: list[str] | None):
        self.program = program
        self.profile = profile
        self.source = source
        self.warnings = warnings
        self.passes: list[Pass] = []
        # machine state
        self.racking = 0.0
        self.floor_r = 0
        self.quarter = False
        self.stitch = profile.stitch_number
        self.xfer_stitch = 0
        self.speed = profile.speed_number
        self.presser_mode = "off"
        self.pause = False
        self.side = RIGHT
        # carriers
        self.allowed = self._allowed_carriers()
        self.active: set[str] = set()
        self.pending: dict[str, tuple[tuple[str, ...], bool, int]] = {}  # c -> (set, hook, line)
        self.brought_in: dict[str, int] = {}  # carrier -> line of its in
        self.pos: dict[str, int] = {}  # carrier -> physical position (4 per slot)
        self.last_slot: dict[str, int] = {}
        self.hook: tuple[str, ...] | None = None
        self.hook_first_dir: str | None = None
        self.checked_sets: dict[tuple[str, ...], int] = {}  # active carrier sets -> code
        # the open (last) pass
        self.cur: Pass | None = None
        self.cur_key: tuple | None = None
        self.cur_last_pos = 0
        self.cur_last_slot = 0
        self.cur_last_op = ""
        self.cur_beds = 0
        self.cur_slotmap: dict[int, tuple[int, bool, bool]] = {}
        self.cur_presser: tuple[str, bool] = ("off", False)
        # True while the open pass is a yarn pass whose key equals the current state's (a
        # knit/tuck with its carriers and direction may then join it via ``_fast_yarn``)
        self.fast_ok = False
        # extent
        self.min_slot: int | None = None
        self.max_slot: int | None = None
        self.bed_width, self.position_mode = self._bed_and_position()

    # --- errors and headers ---------------------------------------------------------------
    def fail(self, ins: Instruction | None, message: str) -> DatEncodeError:
        return DatEncodeError(message, line=ins.line if ins is not None and ins.line else None,
                              path=self.source)

    def header_fail(self, name: str, message: str) -> DatEncodeError:
        return DatEncodeError(message, line=_header_line(self.program, name), path=self.source)

    def _allowed_carriers(self) -> frozenset[str]:
        header = self.program.headers.get("Carriers")
        if header is not None and tuple(header.split()) != codes.CARRIER_NAMES:
            raise self.header_fail("Carriers", f"Carriers header {header!r}: the SWG .dat has "
                                   "exactly the carriers ';;Carriers: 1 2 3 4 5 6 7 8 9 10'")
        return frozenset(codes.CARRIER_NAMES) & frozenset(self.profile.carriers)

    def _bed_and_position(self) -> tuple[int, str]:
        headers = self.program.headers
        width = self.profile.needles
        if "Width" in headers:
            try:
                width = int(headers["Width"])
            except ValueError:
                raise self.header_fail("Width", f"Width header {headers['Width']!r} is not a "
                                       "whole number of needles") from None
            if not 1 <= width <= self.profile.needles:
                raise self.header_fail("Width", f"Width header {width} is outside 1.."
                                       f"{self.profile.needles} (the {self.profile.model} bed)")
        position = headers.get("Position", "Center")
        if position not in POSITIONS:
            raise self.header_fail("Position", f"Position header {position!r}: expected one of "
                                   f"{', '.join(POSITIONS)}")
        return width, position

    # --- the main loop --------------------------------------------------------------------
    def run(self) -> Formation:
        handlers = {
            "knit": self.op_knit_tuck, "tuck": self.op_knit_tuck, "miss": self.op_miss,
            "split": self.op_split, "xfer": self.op_xfer, "drop": self.op_drop,
            "amiss": self.op_amiss, "rack": self.op_rack, "in": self.op_in,
            "inhook": self.op_in, "out": self.op_out, "outhook": self.op_out,
            "releasehook": self.op_releasehook, "stitch": self.op_stitch,
            "pause": self.op_pause, "x-stitch-number": self.op_stitch_number,
            "x-xfer-stitch-number": self.op_xfer_stitch_number,
            "x-speed-number": self.op_speed_number, "x-presser-mode": self.op_presser_mode,
        }
        fast = self._fast_yarn
        for ins in self.program.instructions:
            op = ins.op
            if (op == "knit" or op == "tuck") and self.fast_ok and fast(ins):
                continue
            handler = handlers.get(op)
            if handler is not None:
                handler(ins)
            elif ins.op in IGNORED_EXTENSIONS:
                if self.warnings is not None:
                    self.warnings.append(f"line {ins.line}: {ins.op} is a Kniterate extension; "
                                         "ignored for the SWG")
            elif ins.op == "x-sub-roller-number":
                raise self.fail(ins, "x-sub-roller-number has no option line in this .dat "
                                "encoder; remove it (the sub roller keeps its machine setting)")
            else:
                raise self.fail(ins, f"{ins.op} is not an operation the SWG .dat encoder knows; "
                                "remove it or write it as a supported knitout operation")
        return self.finish()

    def finish(self) -> Formation:
        last = self.program.instructions[-1] if self.program.instructions else None
        if self.cur is None:
            raise self.fail(last, "the program has no needle operations: nothing to encode")
        self._close()
        left_in = sorted(self.active | set(self.pending), key=int)
        if left_in:
            c = left_in[0]
            raise self.fail(last, f"carrier {c} is still in at the end of the program (brought "
                            f"in at line {self.brought_in.get(c, '?')}): end with 'out {c}' or "
                            f"'outhook {c}'")
        assert self.min_slot is not None and self.max_slot is not None
        n = self.max_slot - self.min_slot + 1
        if self.position_mode == "Center":
            position = math.floor((self.bed_width - n) / 2 + 0.5)
        elif self.position_mode == "Keep":
            position = self.min_slot
        else:
            position = 1 if self.position_mode == "Left" else 0
        return Formation(self.passes, self.min_slot, self.max_slot, position, self.side,
                         self.pause)

    # --- slots and extent -----------------------------------------------------------------
    def _extend(self, ins: Instruction, slot: int) -> None:
        lo = slot if self.min_slot is None or slot < self.min_slot else self.min_slot
        hi = slot if self.max_slot is None or slot > self.max_slot else self.max_slot
        self.min_slot, self.max_slot = lo, hi
        if hi - lo + 1 > self.bed_width:
            raise self.fail(ins, f"the design is now {hi - lo + 1} needles wide (slots {lo}.."
                            f"{hi}), wider than the {self.bed_width}-needle bed; narrow it")
        if self.position_mode == "Keep" and not (1 <= lo and hi <= self.bed_width):
            raise self.fail(ins, f"Position: Keep but slot {slot} is outside the bed 1.."
                            f"{self.bed_width}; use needles 1..{self.bed_width} or Position: "
                            "Center")

    def _carriers(self, ins: Instruction) -> int:
        """Validate an operation's carriers; returns their code."""
        cs = ins.carriers
        code = self.checked_sets.get(cs)
        if code is not None:
            return code
        self._check_set(ins, cs)
        for c in cs:
            if c not in self.active and c not in self.pending:
                raise self.fail(ins, f"carrier {c} is not in: bring it in with 'in {c}' or "
                                f"'inhook {c}' before line {ins.line}")
        code = codes.carrier_code(cs)
        if not any(c in self.pending for c in cs):
            self.checked_sets[cs] = code
        return code

    def _check_set(self, ins: Instruction, cs: tuple[str, ...]) -> None:
        if len(cs) > 2:
            raise self.fail(ins, f"{len(cs)} carriers ({' '.join(cs)}) in one operation: the "
                            "SWG carrier code holds at most two; plate at most two yarns")
        if len(set(cs)) != len(cs):
            raise self.fail(ins, f"carrier {cs[0]} named twice in one operation")
        for c in cs:
            if c not in self.allowed:
                raise self.fail(ins, f"unknown carrier {c!r}: the {self.profile.model} has "
                                f"carriers {' '.join(sorted(self.allowed, key=int))}")

    def _no_slider(self, ins: Instruction, what: str) -> None:
        assert ins.needle is not None
        if ins.needle.is_slider:
            raise self.fail(ins, f"{what} on slider {ins.needle}: sliders only hold "
                            "transferred loops; use the hook needle "
                            f"{ins.needle.bed[0]}{ins.needle.index}")

    # --- needle operations ----------------------------------------------------------------
    def op_knit_tuck(self, ins: Instruction) -> None:
        if not ins.carriers:
            (self.op_drop if ins.op == "knit" else self.op_amiss)(ins)
            return
        self._no_slider(ins, ins.op)
        self._yarn(ins, ins.op)

    def op_miss(self, ins: Instruction) -> None:
        self._no_slider(ins, "miss")
        self._yarn(ins, "miss")

    def _yarn(self, ins: Instruction, op: str) -> None:
        needle = ins.needle
        assert needle is not None and ins.direction is not None
        code = self._carriers(ins)
        back = needle.bed == "b"
        slot = needle.index + self.floor_r if back else needle.index
        pos = 4 * slot + 1 if back and self.quarter else 4 * slot
        d = ins.direction
        key = (YARN, d, self.racking, ins.carriers, self.stitch, self.speed, self.presser_mode,
               self.hook is not None)
        cur = self.cur
        if cur is not None and key == self.cur_key and not self.pause and (
                pos > self.cur_last_pos if d == "+" else pos < self.cur_last_pos):
            if slot != self.cur_last_slot:
                cur.slots.append(slot)
                cur.colours.append(codes.SINGLE_COLOUR[(op, back)])
                self.cur_last_pos, self.cur_last_slot, self.cur_last_op = pos, slot, op
                self.cur_beds |= 2 if back else 1
                if slot < self.min_slot or slot > self.max_slot:
                    self._extend(ins, slot)
                self.fast_ok = True
                return
            if op != "miss" and self.cur_last_op != "miss":
                pair = (self.cur_last_op, op) if d == "+" else (op, self.cur_last_op)
                cur.colours[-1] = codes.PAIR_COLOUR[pair]
                self.cur_last_pos, self.cur_last_op = pos, "pair"
                self.cur_beds = 3
                self.fast_ok = True
                return
        self._open_directed(ins, YARN, d, slot, pos, codes.SINGLE_COLOUR[(op, back)], code, key)
        self.cur_last_op = op
        self.cur_beds = 2 if back else 1
        self.fast_ok = True

    def _fast_yarn(self, ins: Instruction) -> bool:
        """The common case of ``_yarn``: a knit/tuck on a hook needle that joins the open yarn
        pass at a new slot. Returns False (nothing done) whenever anything else may apply."""
        cur = self.cur
        if ins.carriers != cur.carriers or ins.direction != cur.direction:
            return False
        needle = ins.needle
        bed = needle.bed
        if bed == "f":
            slot = needle.index
            pos = 4 * slot
            back = False
        elif bed == "b":
            slot = needle.index + self.floor_r
            pos = 4 * slot + 1 if self.quarter else 4 * slot
            back = True
        else:
            return False
        if ((pos <= self.cur_last_pos) if ins.direction == "+" else (pos >= self.cur_last_pos)
                ) or slot == self.cur_last_slot or slot < self.min_slot or slot > self.max_slot:
            return False
        cur.slots.append(slot)
        cur.colours.append(codes.SINGLE_COLOUR[(ins.op, back)])
        self.cur_last_pos, self.cur_last_slot, self.cur_last_op = pos, slot, ins.op
        self.cur_beds |= 2 if back else 1
        return True

    def op_split(self, ins: Instruction) -> None:
        if not ins.carriers:
            self.op_xfer(ins)
            return
        src, dst = ins.needle, ins.needle2
        assert src is not None and dst is not None and ins.direction is not None
        if src.is_slider:
            raise self.fail(ins, f"split from slider {src}: loops are split from hook needles")
        if dst.is_slider:
            raise self.fail(ins, f"split onto slider {dst}: split-via-slider (with its return "
                            "codes) is not supported by this encoder; split hook to hook")
        front = self._aligned(ins, src, dst)
        code = self._carriers(ins)
        slot = front
        pos = 4 * slot
        d = ins.direction
        key = (SPLIT, d, self.racking, ins.carriers, self.stitch, self.speed,
               self.presser_mode, self.hook is not None)
        colour = codes.SPLIT_F if src.is_front else codes.SPLIT_B
        if self.cur is not None and key == self.cur_key and not self.pause and (
                pos > self.cur_last_pos if d == "+" else pos < self.cur_last_pos):
            self.cur.slots.append(slot)
            self.cur.colours.append(colour)
            self.cur_last_pos, self.cur_last_slot = pos, slot
            self._extend(ins, slot)
            return
        self._open_directed(ins, SPLIT, d, slot, pos, colour, code, key)
        self.cur_beds = 3

    def _aligned(self, ins: Instruction, src, dst) -> int:
        """Check a transfer/split pair; returns the front needle's index (its slot)."""
        if src.is_front == dst.is_front:
            raise self.fail(ins, f"{ins.op} {src} {dst}: both needles are on the "
                            f"{'front' if src.is_front else 'back'} side; a loop moves to the "
                            "opposite bed (e.g. f5 to b5)")
        if src.is_slider and dst.is_slider:
            raise self.fail(ins, f"{ins.op} {src} {dst}: slider to slider is impossible; go "
                            "through a hook needle")
        if self.quarter:
            raise self.fail(ins, f"{ins.op} at racking {self.racking:g}: needles are only "
                            "aligned at a whole racking; rack to an integer first")
        front, back = (src, dst) if src.is_front else (dst, src)
        if front.index != back.index + self.floor_r:
            raise self.fail(ins, f"{ins.op} {src} {dst}: not aligned at racking "
                            f"{self.floor_r} ({front} faces b{front.index - self.floor_r}); "
                            f"rack {front.index - back.index} first")
        return front.index

    def op_xfer(self, ins: Instruction) -> None:
        src, dst = ins.needle, ins.needle2
        assert src is not None and dst is not None
        if src.is_slider and dst.is_slider:
            raise self.fail(ins, f"{ins.op} {src} {dst}: slider to slider is impossible; go "
                            "through a hook needle")
        if src.is_slider or dst.is_slider:
            if not self.profile.sliders:
                raise self.fail(ins, f"{ins.op} {src} {dst}: the {self.profile.model} profile "
                                "has no sliders")
            slider = codes.FROM_SLIDERS if src.is_slider else codes.TO_SLIDERS
        else:
            slider = 0
        slot = self._aligned(ins, src, dst)
        colour = codes.XFER_F if src.is_front else codes.XFER_B
        key = (XFER, self.racking, self.xfer_stitch, self.speed, slider)
        self._undirected(ins, XFER, key, slot, colour, back=False, op="xfer")
        self.cur.slider = slider

    def op_drop(self, ins: Instruction) -> None:
        self._no_slider(ins, "drop")
        self._loose(ins, DROP, "knit")

    def op_amiss(self, ins: Instruction) -> None:
        self._no_slider(ins, "a-miss")
        self._loose(ins, AMISS, "tuck")

    def _loose(self, ins: Instruction, kind: str, op: str) -> None:
        """A carrier-less knit (drop) or tuck (a-miss)."""
        needle = ins.needle
        assert needle is not None
        back = needle.bed == "b"
        slot = needle.index + self.floor_r if back else needle.index
        key = (kind, self.racking, self.stitch, self.speed)
        self._undirected(ins, kind, key, slot, codes.SINGLE_COLOUR[(op, back)], back, op)

    def _undirected(self, ins: Instruction, kind: str, key: tuple, slot: int, colour: int,
                    back: bool, op: str) -> None:
        cur = self.cur
        if cur is not None and key == self.cur_key and not self.pause:
            held = self.cur_slotmap.get(slot)
            if held is None:
                self.cur_slotmap[slot] = (len(cur.slots), back, False)
                cur.slots.append(slot)
                cur.colours.append(colour)
                self.cur_beds |= 2 if back else 1
                self._extend(ins, slot)
                return
            index, held_back, paired = held
            if self.quarter and not paired and held_back != back:
                cur.colours[index] = codes.PAIR_COLOUR[(op, op)]
                self.cur_slotmap[slot] = (index, held_back, True)
                self.cur_beds = 3
                return
        self._extend(ins, slot)
        self._close()
        if kind == XFER:
            direction = None
        else:
            direction = "+" if self.side == LEFT else "-"
        stitch = self.xfer_stitch if kind == XFER else self.stitch
        p = self._append(Pass(kind, direction, self.racking, (), stitch, self.speed, [slot],
                              [colour], line=ins.line), ins)
        if direction is None:
            self.side = RIGHT if self.side == LEFT else LEFT
        else:
            self.side = RIGHT if direction == "+" else LEFT
        self.cur, self.cur_key = p, key
        self.cur_slotmap = {slot: (0, back, False)}
        self.cur_beds = 2 if back else 1

    def _open_directed(self, ins: Instruction, kind: str, d: str, slot: int, pos: int,
                       colour: int, code: int, key: tuple) -> None:
        """Start a yarn or split pass (with kickbacks, carrier insertion, carriage side)."""
        self._extend(ins, slot)
        self._close()
        cs = ins.carriers
        gripper = hook = 0
        if any(c in self.pending for c in cs):
            group = self.pending.get(cs[0])
            if group is None or group[0] != cs:
                first = next(c for c in cs if c in self.pending)
                g = self.pending[first]
                raise self.fail(ins, f"carriers {' '.join(cs)} used first here, but line {g[2]} "
                                f"brought in {' '.join(g[0])}: the first use must name exactly "
                                "the set brought in (the gripper code names one set)")
            gripper = code
            if group[1]:
                hook = codes.HOOK_IN
                self.hook = cs
                self.hook_first_dir = d
            for c in cs:
                del self.pending[c]
                self.active.add(c)
            self.checked_sets.clear()
        else:
            self._kickbacks(ins, cs, d, pos)
        p = Pass(kind, d, self.racking, cs, self.stitch, self.speed, [slot], [colour],
                 gripper=gripper, hook=hook, line=ins.line)
        self._directed(p, ins)
        # an inhook's first use puts the carriers on the hook: the key's last field says so
        self.cur, self.cur_key = p, key[:-1] + (self.hook is not None,)
        self.cur_last_pos, self.cur_last_slot = pos, slot
        self.cur_presser = (self.presser_mode, self.hook is not None)

    def _kickbacks(self, ins: Instruction, cs: tuple[str, ...], d: str, pos: int) -> None:
        wrong = [c for c in cs if c in self.pos and
                 (self.pos[c] > pos if d == "+" else self.pos[c] < pos)]
        if not wrong:
            return
        slot = pos // 4
        back_d = "-" if d == "+" else "+"
        groups = [cs] if len(wrong) == len(cs) else [(c,) for c in wrong]
        for group in groups:
            p = Pass(MOVE, back_d, self.racking, group, self.stitch, self.speed, [slot],
                     [codes.SOFT_MISS], line=ins.line)
            self._directed(p, ins)
            for c in group:
                self.pos[c] = 4 * slot + (2 if back_d == "+" else -2)

    def _directed(self, p: Pass, ins: Instruction | None) -> None:
        assert p.direction is not None
        p.carriage_move = self.side == (RIGHT if p.direction == "+" else LEFT)
        self.side = RIGHT if p.direction == "+" else LEFT
        self._append(p, ins)

    def _append(self, p: Pass, ins: Instruction | None) -> Pass:
        if len(self.passes) + 1 + FIXED_ROWS > MAX_HEIGHT:
            raise self.fail(ins, f"more than {MAX_HEIGHT - FIXED_ROWS} carriage passes: a .dat "
                            "holds at most 65535 rows; split the program into several files")
        p.pause, self.pause = self.pause, False
        self.passes.append(p)
        return p

    def _close(self) -> None:
        """Finish the open pass: carrier positions after it, and its presser (R11)."""
        cur = self.cur
        self.fast_ok = False
        if cur is None or self.cur_key is None:
            return
        self.cur_key = None  # nothing joins it any more
        if cur.kind not in (YARN, SPLIT):
            return
        last = self.cur_last_slot
        for c in cur.carriers:
            self.pos[c] = 4 * last + (2 if cur.direction == "+" else -2)
            self.last_slot[c] = last
        mode, hooked = self.cur_presser
        cur.presser = mode == "on" or (mode == "auto" and not hooked and cur.hook == 0
                                       and self.cur_beds != 3)

    # --- carriers -------------------------------------------------------------------------
    def op_in(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        cs = ins.carriers
        self._check_set(ins, cs)
        for c in cs:
            if c in self.active or c in self.pending:
                raise self.fail(ins, f"{ins.op} {c}: carrier {c} is already in (line "
                                f"{self.brought_in[c]}); take it out first or drop this line")
        hook = ins.op == "inhook"
        if hook and (self.hook is not None or any(g[1] for g in self.pending.values())):
            held = self.hook or next(g[0] for g in self.pending.values() if g[1])
            raise self.fail(ins, f"inhook {' '.join(cs)}: the yarn inserting hook still holds "
                            f"{' '.join(held)}; releasehook {' '.join(held)} first")
        for c in cs:
            self.pending[c] = (cs, hook, ins.line)
            self.brought_in[c] = ins.line
            self.pos.pop(c, None)
        self.checked_sets.clear()

    def op_releasehook(self, ins: Instruction) -> None:
        cs = ins.carriers
        if self.hook is None:
            pend = [g for g in self.pending.values() if g[1]]
            if pend:
                raise self.fail(ins, f"releasehook {' '.join(cs)}: the hooked carriers "
                                f"{' '.join(pend[0][0])} have not knitted yet; release after "
                                "at least one stitch")
            raise self.fail(ins, f"releasehook {' '.join(cs)}: the hook holds nothing (no "
                            "inhook before)")
        if set(cs) != set(self.hook) or len(cs) != len(self.hook):
            raise self.fail(ins, f"releasehook {' '.join(cs)}: the hook holds "
                            f"{' '.join(self.hook)}; name exactly that set")
        self._close()
        hooked = self.hook
        d = self.hook_first_dir
        assert d is not None
        slot = self.last_slot[hooked[0]]
        if self.side == (RIGHT if d == "+" else LEFT):
            # KnitPaint refuses a hook release on a carriage-move row: move across empty first
            self._directed(Pass(MOVE, "-" if d == "+" else "+", self.racking, (), self.stitch,
                                self.speed, [slot], [codes.SOFT_MISS], line=ins.line), ins)
        self._directed(Pass(MOVE, d, self.racking, hooked, self.stitch, self.speed, [slot],
                            [codes.SOFT_MISS], hook=codes.HOOK_RELEASE, line=ins.line), ins)
        for c in hooked:
            self.pos[c] = 4 * slot + (2 if d == "+" else -2)
        self.hook = None
        self.hook_first_dir = None

    def op_out(self, ins: Instruction) -> None:
        cs = ins.carriers
        self._check_set(ins, cs)
        for c in cs:
            if c in self.pending:
                raise self.fail(ins, f"{ins.op} {c}: carrier {c} was brought in (line "
                                f"{self.brought_in[c]}) but never knitted; knit with it or "
                                "remove both lines")
            if c not in self.active:
                raise self.fail(ins, f"{ins.op} {c}: carrier {c} is not in")
        hooked = self.hook is not None
        if ins.op == "out" and hooked and set(cs) & set(self.hook):
            raise self.fail(ins, f"out {' '.join(cs)}: still held by the yarn inserting hook; "
                            f"releasehook {' '.join(self.hook)} first")
        if ins.op == "outhook" and hooked:
            raise self.fail(ins, f"outhook {' '.join(cs)}: the yarn inserting hook holds "
                            f"{' '.join(self.hook)}; releasehook it first")
        self._close()
        code = codes.carrier_code(cs)
        hook = codes.HOOK_OUT if ins.op == "outhook" else 0
        cur = self.cur
        if (cur is not None and cur is self.passes[-1] and cur.kind in (YARN, SPLIT)
                and cur.direction == "+" and cur.carriers == cs and cur.gripper == 0
                and cur.hook == 0 and not self.pause):
            cur.gripper = codes.GRIPPER_OUT + code
            cur.hook = hook
            if hook:
                cur.presser = self.cur_presser[0] == "on"
        else:
            slot = max(self.last_slot[c] for c in cs)
            self._directed(Pass(MOVE, "+", self.racking, cs, self.stitch, self.speed, [slot],
                                [codes.SOFT_MISS], gripper=codes.GRIPPER_OUT + code, hook=hook,
                                line=ins.line), ins)
        for c in cs:
            self.active.discard(c)
            self.pos.pop(c, None)
        self.checked_sets.clear()

    # --- machine settings -----------------------------------------------------------------
    def op_rack(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        r = float(ins.value)  # type: ignore[arg-type]
        whole = math.floor(r)
        limit = min(self.profile.rack_limit, MAX_RACK)
        if r - whole not in (0.0, 0.25):
            raise self.fail(ins, f"rack {r:g}: the SWG racks by whole pitches or whole + 0.25 "
                            "(quarter pitch for all-needle knitting)")
        if abs(r) > limit:
            raise self.fail(ins, f"rack {r:g}: beyond the {self.profile.model} racking limit "
                            f"±{limit}")
        self.racking, self.floor_r, self.quarter = r, whole, r != whole

    def _in_range(self, ins: Instruction, value, lo: int, hi: int, what: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
            raise self.fail(ins, f"{ins.op} {value}: {what} must be a whole number in {lo}..{hi}"
                            f" on the {self.profile.model}")
        return value

    def op_stitch_number(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        lo, hi = self.profile.stitch_range
        self.stitch = self._in_range(ins, ins.value, max(lo, 1), min(hi, 255), "stitch number")

    def op_xfer_stitch_number(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        _, hi = self.profile.stitch_range
        self.xfer_stitch = self._in_range(ins, ins.value, 0, min(hi, 255),
                                          "transfer stitch number (0 = machine default)")

    def op_speed_number(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        lo, hi = self.profile.speed_range
        self.speed = self._in_range(ins, ins.value, max(lo, 0), min(hi, 15), "speed number")

    def op_stitch(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        number = codes.STITCH_TABLE.get(tuple(ins.values))
        if number is None:
            pairs = " ".join(f"({a},{b})" for a, b in codes.STITCH_TABLE)
            raise self.fail(ins, f"stitch {' '.join(f'{v:g}' for v in ins.values)}: not in the "
                            f"SWG stitch table; use one of {pairs} or x-stitch-number")
        lo, hi = self.profile.stitch_range
        self.stitch = self._in_range(ins, number, lo, hi, "stitch number")

    def op_presser_mode(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        if ins.value not in ("on", "off", "auto"):
            raise self.fail(ins, f"x-presser-mode {ins.value}: expected on, off or auto")
        self.presser_mode = str(ins.value)

    def op_pause(self, ins: Instruction) -> None:
        self.fast_ok = False  # the state key may change: take the full path
        self.pause = True
