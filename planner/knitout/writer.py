"""``Program`` → knitout text (the inverse of ``reader``; a round trip keeps every record)."""

from __future__ import annotations

from pathlib import Path

from planner.knitout.program import Instruction, Program


def _number(x: float | int) -> str:
    """Shortest exact spelling: 1 not 1.0, 0.25 stays 0.25."""
    if isinstance(x, float) and x.is_integer():
        return str(int(x))
    return repr(x) if isinstance(x, float) else str(x)


def format_instruction(ins: Instruction) -> str:
    """One knitout line for ``ins`` (with its trailing comment, if any)."""
    words = [ins.op]
    if ins.direction is not None:
        words.append(ins.direction)
    if ins.needle is not None:
        words.append(str(ins.needle))
    if ins.needle2 is not None:
        words.append(str(ins.needle2))
    words.extend(ins.carriers)
    if ins.values:
        words.extend(_number(v) for v in ins.values)
    if ins.value is not None and ins.value != "":
        words.append(ins.value if isinstance(ins.value, str) else _number(ins.value))
    text = " ".join(words)
    return f"{text} ;{ins.comment}" if ins.comment else text


def knitout_text(program: Program) -> str:
    """The whole program as knitout text, ending in a newline."""
    out = [f";!knitout-{program.version}"]
    out.extend(f";;{name}: {value}" for name, value in program.headers.items())
    for i, ins in enumerate(program.instructions):
        out.extend(f";{c}" for c in program.comments.get(i, ()))
        out.append(format_instruction(ins))
    out.extend(f";{c}" for c in program.comments.get(len(program.instructions), ()))
    return "\n".join(out) + "\n"


def write_knitout(program: Program, path: str | Path) -> None:
    """Write ``program`` to ``path`` (through a temporary file, so no half file is left)."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(knitout_text(program), encoding="utf-8")
    tmp.replace(p)
