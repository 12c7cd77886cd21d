"""Second opinion on a knitout program: an independent model of the machine (the peer oracle).

The PyPI packages ``knitout-interpreter`` and ``virtual-knitting-machine`` (the knitout
interpreter and virtual knitting machine of the Northeastern knitting group) model a Shima
SWG091N2 with rules written apart from this project: the yarn inserting hook, long floats,
racking, loop holding. ``peer_check`` runs their executor over a program and returns a typed
verdict. The packages are optional (the ``test`` extra pins them); they are imported only when
a check runs, so ``plan`` works without them (``peer_available``).

What the peer's grammar lacks is adapted, never dropped silently (``PeerVerdict.adapted``
counts the lines): ``x-`` extension instructions (stitch and speed numbers: no effect on the
machine state the peer models) and ``;;Yarn-C:`` headers that are not in the peer's
``plies-weight colour`` form become comments on the same line, so every line number the peer
reports is the program's own. The peer counts lines from 0; the verdict counts from 1.

The peer stops at its first error (``errors`` then has one entry); warnings are collected
with the line of the instruction that raised them (the peer executes a carriage pass at a
time, so a warning names an instruction of the pass that raised it).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import asdict, dataclass, field
from importlib import metadata

from planner.errors import KnitStationError
from planner.knitout.protocol_checks import protocol_checks_cached
from planner.profile import MachineProfile

PACKAGES = ("knitout-interpreter", "virtual-knitting-machine")
_PEER_YARN = re.compile(r"^;;Yarn-\d+:\s*\d+-\d+\s+[A-Za-z_]\w*\s*$")


class PeerUnavailable(KnitStationError):
    """The peer packages are not installed."""


@dataclass(frozen=True)
class PeerIssue:
    """One error or warning of the peer: its class, the 1-based knitout line, the message."""

    kind: str
    line: int | None
    message: str

    def text(self) -> str:
        where = f"line {self.line}: " if self.line is not None else ""
        return f"{where}{self.kind}: {self.message}"


@dataclass(frozen=True)
class PeerVerdict:
    """What the peer made of a program."""

    errors: tuple[PeerIssue, ...]
    warnings: tuple[PeerIssue, ...]
    passes: int | None  # carriage passes the peer executed (None when it stopped on an error)
    adapted: int  # lines turned into comments for the peer's grammar (module docstring)
    versions: dict[str, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.errors

    @property
    def hook_or_float_warnings(self) -> tuple[PeerIssue, ...]:
        """Warnings about long floats or the yarn inserting hook (the issue-11 targets)."""
        return tuple(w for w in self.warnings
                     if "float" in w.kind.lower() or "hook" in w.kind.lower())

    def summary(self) -> str:
        if self.errors:
            return f"peer refuses the program: {self.errors[0].text()}"
        kinds: dict[str, int] = {}
        for w in self.warnings:
            kinds[w.kind] = kinds.get(w.kind, 0) + 1
        shown = ", ".join(f"{k} ×{n}" for k, n in sorted(kinds.items())) or "no warnings"
        return f"peer accepts the program ({self.passes} passes; {shown})"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["ok"] = self.ok
        d["summary"] = self.summary()
        return d

    def report_dict(self, limit: int = 20) -> dict:
        """For ``report.json``: counts per kind, the errors, the first ``limit`` warnings."""
        kinds: dict[str, int] = {}
        for w in self.warnings:
            kinds[w.kind] = kinds.get(w.kind, 0) + 1
        return {"ok": self.ok, "summary": self.summary(), "errors": [asdict(e) for e in
                                                                   self.errors],
                "warning_counts": kinds, "hook_or_float_warnings":
                len(self.hook_or_float_warnings),
                "warnings": [asdict(w) for w in self.warnings[:limit]], "passes": self.passes,
                "adapted_lines": self.adapted, "versions": self.versions}


def peer_available() -> bool:
    """True if both peer packages can be imported."""
    try:
        import knitout_interpreter  # noqa: F401
        import virtual_knitting_machine  # noqa: F401
    except ImportError:
        return False
    return True


def peer_versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "missing"
    return out


def adapt_for_peer(text: str) -> tuple[str, int]:
    """The program with the lines the peer cannot parse commented out (same line numbers),
    and how many lines changed."""
    out = []
    changed = 0
    for line in text.splitlines():
        stripped = line.lstrip()
        if stripped.startswith("x-") or (stripped.startswith(";;Yarn-")
                                         and not _PEER_YARN.match(stripped)):
            out.append(";" + stripped.lstrip(";"))
            changed += 1
        else:
            out.append(line)
    return "\n".join(out) + "\n", changed


def _one_line(exc: BaseException) -> str:
    inner = getattr(exc, "error", None) or exc
    text = getattr(inner, "message", None) or str(inner)
    return " ".join(str(text).split())


def peer_check(text: str, profile: MachineProfile | None = None) -> PeerVerdict:
    """Run the peer's executor over knitout ``text`` on the profile's machine (needles,
    racking, carriers, hook, maximum float); raises ``PeerUnavailable`` without the packages."""
    if not peer_available():
        raise PeerUnavailable("the peer check needs the packages knitout-interpreter and "
                              "virtual-knitting-machine: pip install -e '.[test]'")
    from knitout_interpreter.knitout_errors.Knitout_Error import Knitout_Error
    from knitout_interpreter.knitout_execution import Knitout_Executer
    from knitout_interpreter.knitout_execution_structures.Knitout_Knitting_Machine import (
        Knitout_Machine_Specification,
    )
    from knitout_interpreter.knitout_language.Knitout_Parser import parse_knitout

    profile = profile or MachineProfile()
    spec = Knitout_Machine_Specification(
        gauge=profile.gauge, carrier_count=len(profile.carriers), needle_count=profile.needles,
        maximum_rack=profile.rack_limit, maximum_float=profile.max_float,
        maximum_loop_hold=profile.max_stacked, hook_size=profile.hook_reach)
    adapted, changed = adapt_for_peer(text)
    found: list[PeerIssue] = []
    current: list[int | None] = [None]

    class _Tracked(Knitout_Executer):
        # remembers the line being executed, so a warning can name it
        def _execute_and_add_instruction(self, instruction):  # type: ignore[override]
            if instruction.has_line_number:
                current[0] = instruction.original_line_number + 1
            return super()._execute_and_add_instruction(instruction)

    def record(message, category, filename, lineno, file=None, line=None):  # noqa: ARG001
        kind = category.__name__
        text = " ".join(str(message).split()).removeprefix(f"{kind}:").strip()
        found.append(PeerIssue(kind, current[0], text))

    errors: list[PeerIssue] = []
    passes: int | None = None
    # protocol_checks_cached: the peer's protocol isinstance tests dominate its time on 3.11
    with warnings.catch_warnings(), protocol_checks_cached():
        warnings.simplefilter("always")
        warnings.showwarning = record
        try:
            program = parse_knitout(adapted, pattern_is_file=False)
            executer = _Tracked(program, spec)
            passes = executer.execution_time
        except Knitout_Error as exc:
            line = getattr(exc, "line_number", None)
            errors.append(PeerIssue(type(getattr(exc, "error", exc)).__name__,
                                    None if line is None else line + 1, _one_line(exc)))
        except Exception as exc:  # the peer's own checks raise plain exceptions too
            errors.append(PeerIssue(type(exc).__name__, current[0], _one_line(exc)))
    return PeerVerdict(tuple(errors), tuple(found), passes, changed, peer_versions())
