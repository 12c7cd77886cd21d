"""What the simulated machine checks before it accepts a file as a knitting program.

The container is checked when a file is committed (so a sender learns at once that it is not a
program); decoding and option ranges when it is started (as a machine processes a selected
file), which keeps a commit fast for large files. Order (cheapest first, each failure a
``ProgramRejected`` with a protocol error code and a message that says what and where):

1. container: a ``.dat`` header (0x600 bytes at least, the two 1000 magic values at offsets 8
   and 16, x/y bounds in order, pixel data in whole (colour, run) pairs, the pattern no wider
   than the bed), or knitout text (``;!knitout-N`` first line; accepted so programs can be
   knitted before a .dat exists);
2. decoding: the project's codec (``drivers.shima.decode_dat``) turns the .dat into a
   ``Program``; its errors are passed on with their byte offset;
3. option ranges against the machine profile: carriers declared and used are the profile's,
   ``x-stitch-number`` and ``x-speed-number`` within the profile's ranges.

Machine rules (yarn in, alignment, racking, stacking, held loops) are not checked here: the
virtual bed finds them while knitting and the job stops with a fault at that course.
"""

from __future__ import annotations

import struct

from drivers.link.error_codes import ErrorCode
from planner.errors import KnitStationError, MachineError
from planner.knitout.program import Program
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile

DAT_HEADER = 0x600
DAT_MAGIC = 1000
#: Columns a .dat row has besides needle slots (option blocks and margins, dat-format.md §2.2).
DAT_MARGIN = 110


class ProgramRejected(MachineError):
    """The machine refuses the file as a program; ``code`` names the protocol error."""

    def __init__(self, message: str, *, code: ErrorCode):
        super().__init__(message)
        self.code = code


def check_container(name: str, data: bytes, profile: MachineProfile) -> None:
    """Step 1 only (cheap, done at commit): a .dat header that fits the bed, or knitout text."""
    if data.startswith(b";!knitout-"):
        try:
            data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ProgramRejected(f"{name}: knitout text is not UTF-8 at byte {exc.start}",
                                  code=ErrorCode.BAD_HEADER) from None
    else:
        check_dat_header(name, data, profile)


def load_program(name: str, data: bytes, profile: MachineProfile) -> Program:
    """All three steps (done when the file is started): the program, or ``ProgramRejected``."""
    check_container(name, data, profile)
    program = (_knitout(name, data) if data.startswith(b";!knitout-")
               else _decode_dat(name, data, profile))
    check_options(name, program, profile)
    return program


def _knitout(name: str, data: bytes) -> Program:
    try:
        return parse_knitout(data.decode("utf-8"), source=name)
    except KnitStationError as exc:
        raise ProgramRejected(str(exc), code=ErrorCode.BAD_HEADER) from None


def check_dat_header(name: str, data: bytes, profile: MachineProfile) -> None:
    if len(data) < DAT_HEADER:
        raise ProgramRejected(f"{name}: {len(data)} bytes is shorter than the {DAT_HEADER}-byte "
                              ".dat header and palette; not a .dat file (or truncated)",
                              code=ErrorCode.BAD_HEADER)
    x_min, y_min, x_max, y_max, magic1 = struct.unpack_from("<5H", data, 0)
    (magic2,) = struct.unpack_from("<H", data, 16)
    if magic1 != DAT_MAGIC or magic2 != DAT_MAGIC:
        raise ProgramRejected(f"{name}: bad .dat magic ({magic1}, {magic2} at offsets 8 and 16, "
                              f"expected {DAT_MAGIC}, {DAT_MAGIC}); not a .dat file",
                              code=ErrorCode.BAD_HEADER)
    if x_max < x_min or y_max < y_min:
        raise ProgramRejected(f"{name}: .dat bounds x {x_min}..{x_max}, y {y_min}..{y_max} are "
                              "empty", code=ErrorCode.BAD_HEADER)
    if (len(data) - DAT_HEADER) % 2:
        raise ProgramRejected(f"{name}: pixel data has an odd length {len(data) - DAT_HEADER}; "
                              "it must be (colour, run) byte pairs (truncated file?)",
                              code=ErrorCode.BAD_SIZE)
    needles = x_max - x_min + 1 - DAT_MARGIN
    if needles > profile.needles:
        raise ProgramRejected(f"{name}: the pattern is {needles} needles wide, the "
                              f"{profile.model} bed has {profile.needles}", code=ErrorCode.BAD_SIZE)


def _decode_dat(name: str, data: bytes, profile: MachineProfile) -> Program:
    try:
        from drivers.shima import decode_dat
    except ImportError:
        raise ProgramRejected(f"{name}: this simulator build has no .dat decoder "
                              "(drivers.shima); send knitout text instead",
                              code=ErrorCode.BAD_HEADER) from None
    try:
        return decode_dat(data, profile)
    except KnitStationError as exc:
        code = ErrorCode.BAD_RUN_LENGTH if "run" in str(exc) else ErrorCode.BAD_SIZE
        raise ProgramRejected(f"{name}: {exc}", code=code) from None


def check_options(name: str, program: Program, profile: MachineProfile) -> None:
    allowed = set(profile.carriers)
    declared = program.carriers
    unknown = [c for c in declared if c not in allowed]
    if unknown:
        raise ProgramRejected(f"{name}: Carriers header names {', '.join(unknown)}; the "
                              f"{profile.model} has {' '.join(profile.carriers)}",
                              code=ErrorCode.OPTION_RANGE)
    ranges = {"x-stitch-number": profile.stitch_range, "x-speed-number": profile.speed_range}
    for ins in program.instructions:
        where = f"{name}:{ins.line}" if ins.line else name
        bad = [c for c in ins.carriers if c not in allowed]
        if bad:
            raise ProgramRejected(f"{where}: {ins.op} uses carrier {bad[0]}, not on the "
                                  f"{profile.model} (carriers {' '.join(profile.carriers)})",
                                  code=ErrorCode.OPTION_RANGE)
        if ins.op in ranges and isinstance(ins.value, int):
            lo, hi = ranges[ins.op]
            if not lo <= ins.value <= hi:
                raise ProgramRejected(f"{where}: {ins.op} {ins.value} is outside {lo}..{hi}",
                                      code=ErrorCode.OPTION_RANGE)
