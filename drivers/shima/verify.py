"""Check a ``.dat`` before it reaches the machine: decode it, run it on the virtual bed, and —
when the knit graph and the knitout it was made from are known — prove the decoded program
makes the graph's fabric.

The proof (``planner.schedule.fidelity``) finds a node's stitches by the ``n<v>/<course>`` tags
of the knitout, which a ``.dat`` cannot carry. The ``.dat`` keeps every needle's sequence of
operations (``drivers.shima.compare``), so each decoded operation is paired with the knitout's
operation at the same place of the same needle's sequence — they must be equal there, or the
``.dat`` is not that knitout — and gets its tag; the proof then runs on the *decoded* program,
its own bed run, its own yarn order. A fault in encoding, decoding or pass formation that moves
a loop, a yarn or a transfer shows as a failed proof naming the node.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from drivers.shima.compare import needle_ops
from planner.errors import KnitStationError
from planner.knitgraph.graph import KnitGraph
from planner.knitout.program import Program
from planner.profile import MachineProfile
from planner.progress import Progress, no_progress
from planner.schedule.errors import FidelityError
from planner.schedule.fidelity import check_program, prove_fidelity

#: what a refusal suggests by default (``send``); other callers say what fits them
SEND_HINT = "fix the program (or send it with --no-verify to let the machine find out)"


class DatCheckError(KnitStationError):
    """A ``.dat`` that would not knit (or not knit its graph) on the virtual bed; exit 3."""

    exit_code = 3


@dataclass(frozen=True)
class DatVerdict:
    instructions: int  # decoded instructions run on the bed
    loops: int  # loops the decoded program forms
    proven: bool  # the fidelity proof ran on the decoded program and held
    wale_links: int = 0
    course_links: int = 0
    #: the decoded program itself, for callers that check more (the stick export's options)
    program: Program | None = field(default=None, compare=False, repr=False)

    def summary(self) -> str:
        proof = (f"; proof on the decoded .dat: {self.wale_links} wale and {self.course_links} "
                 "course links as in the graph") if self.proven else ""
        return f"{self.instructions} instructions, {self.loops} loops on the virtual bed{proof}"


def verify_dat(data: bytes, profile: MachineProfile, *, name: str = "program.dat",
               graph: KnitGraph | None = None, knitout: Program | None = None,
               progress: Progress = no_progress, hint: str = SEND_HINT) -> DatVerdict:
    """Decode ``data`` and run it on the virtual bed (``DatCheckError`` naming the row and the
    rule); with ``graph`` and ``knitout`` also prove the decoded program knits ``graph``."""
    from drivers.shima import decode_dat

    progress("verify", 0.0, f"decoding {name}")
    try:
        decoded = decode_dat(data, profile)
    except KnitStationError as exc:
        raise DatCheckError(f"{name}: does not decode: {exc}") from None
    progress("verify", 0.3, f"running {name} on the virtual bed")
    try:
        fabric = check_program(decoded, profile, source=name)
    except KnitStationError as exc:
        raise DatCheckError(f"{name}: the virtual bed refuses it: {exc}; {hint}") from None
    if graph is None or knitout is None:
        return DatVerdict(len(decoded.instructions), len(fabric.loops), False, program=decoded)
    progress("verify", 0.6, f"proving {name} knits the graph")
    tagged = tag_decoded(decoded, knitout, profile, name)
    try:
        report = prove_fidelity(graph, tagged, profile, fabric=fabric, source=name)
    except FidelityError as exc:
        raise DatCheckError(f"{name}: the decoded .dat does not knit the graph: {exc}") from None
    progress("verify", 1.0, f"{name}: {report.wale_links} wale, {report.course_links} course "
             "links proven")
    return DatVerdict(len(decoded.instructions), len(fabric.loops), True, report.wale_links,
                      report.course_links, program=decoded)


def tag_decoded(decoded: Program, knitout: Program, profile: MachineProfile,
                name: str = "program.dat") -> Program:
    """``decoded`` with each needle operation carrying the comment (node tag) of the knitout
    operation at the same place of the same needle; ``DatCheckError`` where they differ."""
    source = {key: (i, entry) for i, key, entry in needle_ops(knitout, profile)}
    ours = needle_ops(decoded, profile)
    if len(ours) != len(source):
        raise DatCheckError(f"{name}: {len(ours)} needle operations, its knitout has "
                            f"{len(source)}: it is not that program")
    instructions = list(decoded.instructions)
    for i, key, entry in ours:
        got = source.get(key)
        if got is None or got[1] != entry:
            needle, k = key
            want = "nothing" if got is None else str(got[1][:4])
            raise DatCheckError(f"{name}: operation {k + 1} on needle {needle} is "
                                f"{entry[:4]}, the knitout's is {want}")
        comment = knitout.instructions[got[0]].comment
        if comment:
            instructions[i] = replace(instructions[i], comment=comment)
    return replace(decoded, instructions=instructions)
