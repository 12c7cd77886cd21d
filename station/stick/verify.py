"""The check a program passes before it goes on a stick: the same as before a send.

The stick has no machine at the other end to refuse a bad file, so the station does what the
machine would: check the ``.dat`` header against the bed (``simulators.validate.check_dat_header``),
then decode it and run it on the virtual bed with ``drivers.shima.verify.verify_dat`` (what
``send`` runs before a byte goes out: machine-rule breaks such as racking, stacking, loops
dropped or held, named by line), and check the carriers and option ranges of the decoded
program against the profile (``simulators.validate.check_options``, the machine's own check).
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
    from drivers.shima.verify import verify_dat as decode_and_run
    from simulators.passes import course_count, split_passes
    from simulators.validate import check_dat_header, check_options

    try:
        check_dat_header(source, data, profile)
        program = decode_and_run(data, profile, name=source, progress=progress,
                                 hint="plan the job again or fix the program").program
        check_options(source, program, profile)
    except KnitStationError as exc:
        raise ProgramCheckError(f"{source}: not written to the stick, the program would not "
                                f"knit: {exc}") from None
    passes = split_passes(program)
    yarns = sorted({c for ins in program.instructions for c in ins.carriers},
                   key=lambda c: (len(c), c))
    return ProgramFacts(courses=course_count(passes), passes=len(passes), yarns=tuple(yarns))
