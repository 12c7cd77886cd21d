"""The check a program passes before it goes on a stick: the same as before a send.

The stick has no machine at the other end to refuse a bad file, so the station does what the
machine would: check the ``.dat`` header against the bed (``simulators.validate.check_dat_header``),
decode it with the project's codec, check the carriers and option ranges against the profile
(``simulators.validate.check_options``, the machine's own check),
and run the program on the virtual bed (``planner.knitout.bed.VirtualBed``, what
``planner.schedule.fidelity.check_program`` runs, without importing the scheduler), which finds
machine-rule breaks (racking, stacking, loops dropped or held) and names the line.
(When ``drivers/shima/verify.py`` lands, this helper should call it instead.)
"""

from __future__ import annotations

from dataclasses import dataclass

from planner.errors import InputError, KnitStationError
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress


class ProgramCheckError(InputError):
    """The program would not knit: the stick is left as it was (exit 3)."""


@dataclass(frozen=True)
class ProgramFacts:
    courses: int
    passes: int
    yarns: tuple[str, ...]  # carriers the program knits with


def verify_dat(data: bytes, profile: MachineProfile, *, source: str,
               progress: Progress = no_progress) -> ProgramFacts:
    """Decode and check ``data``; its figures, or ``ProgramCheckError`` naming what and where."""
    from drivers.shima import decode_dat
    from planner.knitout.bed import VirtualBed
    from simulators.passes import course_count, split_passes
    from simulators.validate import check_dat_header, check_options

    try:
        check_dat_header(source, data, profile)
        program = decode_dat(data, profile)
        check_options(source, program, profile)
        VirtualBed(profile, source=source).run(program, progress)
    except KnitStationError as exc:
        raise ProgramCheckError(f"{source}: not written to the stick, the program would not "
                                f"knit: {exc}") from None
    passes = split_passes(program)
    yarns = sorted({c for ins in program.instructions for c in ins.carriers},
                   key=lambda c: (len(c), c))
    return ProgramFacts(courses=course_count(passes), passes=len(passes), yarns=tuple(yarns))
